-- Per-tile versions (the etag of a tile on the wire) and the NavRank recompute of §3.5.3.

-- A base tile's version rises whenever one of its landmarks is inserted, updated or deleted.
-- Statement-level triggers with transition tables: one aggregate per statement, so a bulk
-- ingest of a million landmarks costs one GROUP BY, not a million row triggers.
CREATE TABLE tile_versions (
  base_tile bigint PRIMARY KEY,
  version bigint NOT NULL DEFAULT 1
);

CREATE FUNCTION navmark_bump_tile_versions() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
  IF TG_OP = 'INSERT' THEN
    INSERT INTO tile_versions (base_tile) SELECT DISTINCT base_tile FROM new_rows
      ON CONFLICT (base_tile) DO UPDATE SET version = tile_versions.version + 1;
  ELSIF TG_OP = 'UPDATE' THEN
    INSERT INTO tile_versions (base_tile)
      SELECT base_tile FROM new_rows UNION SELECT base_tile FROM old_rows
      ON CONFLICT (base_tile) DO UPDATE SET version = tile_versions.version + 1;
  ELSE
    INSERT INTO tile_versions (base_tile) SELECT DISTINCT base_tile FROM old_rows
      ON CONFLICT (base_tile) DO UPDATE SET version = tile_versions.version + 1;
  END IF;
  RETURN NULL;
END $$;

CREATE TRIGGER landmarks_version_insert AFTER INSERT ON landmarks
  REFERENCING NEW TABLE AS new_rows FOR EACH STATEMENT EXECUTE FUNCTION navmark_bump_tile_versions();
CREATE TRIGGER landmarks_version_update AFTER UPDATE ON landmarks
  REFERENCING OLD TABLE AS old_rows NEW TABLE AS new_rows
  FOR EACH STATEMENT EXECUTE FUNCTION navmark_bump_tile_versions();
CREATE TRIGGER landmarks_version_delete AFTER DELETE ON landmarks
  REFERENCING OLD TABLE AS old_rows FOR EACH STATEMENT EXECUTE FUNCTION navmark_bump_tile_versions();

INSERT INTO tile_versions (base_tile) SELECT DISTINCT base_tile FROM landmarks;

-- Landmarks whose counts changed since the last recompute.
ALTER TABLE landmark_stats ADD COLUMN dirty boolean NOT NULL DEFAULT true;
CREATE INDEX landmark_stats_dirty_idx ON landmark_stats (landmark_id) WHERE dirty;

-- Eq. 80, exactly as navmark::common::NavRank (common/navrank.cc): inliers rank by
-- m(I)/m(Q), outliers without inliers get tau_r0, the rest rank by response / r_max.
-- Rounds with floor(x + 0.5) like the C++ side.
CREATE FUNCTION navmark_navrank(response real, r_max double precision, queried bigint,
                                inliers bigint, outliers bigint, tau_r0 int, tau_r1 int,
                                tau_r2 int, tau_max int)
RETURNS smallint LANGUAGE sql IMMUTABLE PARALLEL SAFE AS $$
  SELECT LEAST(255, GREATEST(0, CASE
    WHEN coalesce(inliers, 0) > 0 THEN
      floor(tau_r2 + LEAST(1.0, inliers::float8 / GREATEST(queried, inliers)) * (tau_max - tau_r2) + 0.5)
    WHEN coalesce(outliers, 0) > 0 THEN tau_r0
    WHEN r_max IS NULL OR r_max <= 0 OR response IS NULL OR response = 'NaN' THEN tau_r1
    ELSE floor(tau_r1 + LEAST(1.0, GREATEST(0.0, response::float8 / r_max)) * (tau_r2 - tau_r1) + 0.5)
  END))::smallint
$$;
