-- The index on abs_scale_m alone serves no query: a tile's k best are read through the
-- tile-rank index and their scale window is checked on the rows visited; boxes and polygons go
-- through the GiST index. The planner used it only to AND a scan of the whole column into a
-- tile query, which LandmarkStore prevents (custom plans). Its cost was real: a fourth scan of
-- the heap in every first-load build (1.4-1.8 s of a 12-15 s load of 1 M landmarks,
-- bench_store_queries --compare-partitions), a btree insert per landmark afterwards, and about
-- 23 bytes a landmark.
DROP INDEX landmarks_scale_idx;
