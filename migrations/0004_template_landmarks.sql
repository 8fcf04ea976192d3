-- Template landmarks (issue: navigating over imagery of another year): a 32 x 32 north-up grey
-- patch of the orthoimage at a fixed ground sample distance, matched on board by correlating
-- oriented-gradient channels (CFOG, Ye et al. 2019) in the window the INS prior predicts.
-- abs_scale_m holds the patch's ground width (32 x its GSD).
ALTER TABLE descriptor_kinds DROP CONSTRAINT descriptor_kinds_distance_check;
ALTER TABLE descriptor_kinds ADD CONSTRAINT descriptor_kinds_distance_check
  CHECK (distance IN ('hamming', 'l2', 'correlation'));
INSERT INTO descriptor_kinds (id, name, descriptor_bytes, distance) VALUES
  (5, 'template', 1024, 'correlation');
