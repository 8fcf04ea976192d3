-- Landmarks partitioned by base-tile range (issue: serve a fleet). A packed base tile is a
-- quadkey with a leading 1 (common/tiles.h), so a range of ids is a square of the map: the 16
-- partitions below are the 16 tiles of zoom 2 (landmarks_q00 ... landmarks_q33, by quadkey),
-- and a tile query, which asks for one base tile or one ancestor's descendant range, reads one
-- partition (the planner prunes the others; tests/integration/server/store/partitions_test.cc).
-- A region's landmarks can be vacuumed, reindexed, detached or reloaded on their own, and a
-- busier range split further with ATTACH PARTITION.
--
-- Keys are chosen so that a distributed PostgreSQL could take this schema unchanged: the
-- primary key (id, base_tile) holds the partition column, as Citus requires of a distribution
-- column, and tile_versions is keyed by base_tile alone, so it co-locates with the landmarks.
-- A unique key on id alone cannot exist on a partitioned table, so landmark_stats no longer
-- has a foreign key to landmarks: ids come from the table's identity sequence and are never
-- reused, and only ingestion inserts landmarks (nothing deletes them).

DROP VIEW landmarks_gis;
ALTER TABLE landmark_stats DROP CONSTRAINT landmark_stats_landmark_id_fkey;
ALTER TABLE landmarks RENAME TO landmarks_unpartitioned;
ALTER INDEX landmarks_pkey RENAME TO landmarks_unpartitioned_pkey;
ALTER INDEX landmarks_tile_rank_idx RENAME TO landmarks_unpartitioned_tile_rank_idx;
ALTER INDEX landmarks_position_idx RENAME TO landmarks_unpartitioned_position_idx;
ALTER INDEX landmarks_scale_idx RENAME TO landmarks_unpartitioned_scale_idx;
ALTER INDEX landmarks_source_idx RENAME TO landmarks_unpartitioned_source_idx;

CREATE TABLE landmarks (
  id bigint GENERATED ALWAYS AS IDENTITY,
  source_id integer NOT NULL,
  descriptor_kind smallint NOT NULL,
  position geometry(PointZ, 4326) NOT NULL,   -- lon, lat, ellipsoidal height (m)
  sigma_h_m real NOT NULL CHECK (sigma_h_m >= 0),  -- 1-sigma horizontal position error
  sigma_v_m real NOT NULL CHECK (sigma_v_m >= 0),  -- 1-sigma vertical position error
  base_tile bigint NOT NULL,                  -- packed Spherical Mercator tile at base_zoom
  abs_scale_m real NOT NULL CHECK (abs_scale_m > 0),  -- keypoint size x reference GSD
  orientation_deg real NOT NULL CHECK (orientation_deg >= 0 AND orientation_deg < 360),
  response real NOT NULL,
  navrank smallint NOT NULL CHECK (navrank BETWEEN 0 AND 255),
  descriptor bytea NOT NULL,
  -- Lookups by id (uploads, NavRank, corrections) use its leading column.
  PRIMARY KEY (id, base_tile)
) PARTITION BY RANGE (base_tile);

-- The zoom-2 squares at the store's base zoom z: tile t of zoom 2 (packed 16-31) holds the
-- base tiles [t << 2(z-2), (t + 1) << 2(z-2)). Anything else (none while base_zoom is fixed)
-- goes to landmarks_other rather than failing an ingest.
DO $$
DECLARE
  z int := (SELECT base_zoom FROM store_settings);
  shift int;
  q int;
BEGIN
  shift := 2 * (z - 2);
  FOR q IN 0..15 LOOP
    EXECUTE format('CREATE TABLE landmarks_q%s%s PARTITION OF landmarks FOR VALUES FROM (%s) TO (%s)',
                   q / 4, q % 4, (16 + q)::bigint << shift, (17 + q)::bigint << shift);
  END LOOP;
END $$;
CREATE TABLE landmarks_other PARTITION OF landmarks DEFAULT;

-- Rows keep their ids; the identity continues after the largest. No trigger exists yet on the
-- new table, so tile versions (the etags clients hold) do not change: the content does not.
INSERT INTO landmarks OVERRIDING SYSTEM VALUE SELECT * FROM landmarks_unpartitioned;
SELECT setval(pg_get_serial_sequence('landmarks', 'id'),
              coalesce((SELECT max(id) FROM landmarks), 0) + 1, false);
DROP TABLE landmarks_unpartitioned;

-- As in 0001, now one index per partition under each.
CREATE INDEX landmarks_tile_rank_idx ON landmarks (descriptor_kind, base_tile, navrank DESC, id);
CREATE INDEX landmarks_position_idx ON landmarks USING gist (position);
CREATE INDEX landmarks_scale_idx ON landmarks (abs_scale_m);
CREATE INDEX landmarks_source_idx ON landmarks (source_id);

-- The statement triggers of 0002 and 0006; on a partitioned table their transition tables
-- hold the rows of every partition, and a correction that moves a landmark across a range
-- boundary is an update of both tiles.
CREATE TRIGGER landmarks_version_insert AFTER INSERT ON landmarks
  REFERENCING NEW TABLE AS new_rows FOR EACH STATEMENT EXECUTE FUNCTION navmark_bump_tile_versions();
CREATE TRIGGER landmarks_version_update AFTER UPDATE ON landmarks
  REFERENCING OLD TABLE AS old_rows NEW TABLE AS new_rows
  FOR EACH STATEMENT EXECUTE FUNCTION navmark_bump_tile_versions();
CREATE TRIGGER landmarks_version_delete AFTER DELETE ON landmarks
  REFERENCING OLD TABLE AS old_rows FOR EACH STATEMENT EXECUTE FUNCTION navmark_bump_tile_versions();

-- 0007's view, unchanged.
CREATE VIEW landmarks_gis AS
SELECT l.id,
       l.source_id,
       s.path AS source_path,
       s.acquisition_date,
       k.name AS kind,
       ST_Z(l.position) AS height_m,
       l.sigma_h_m,
       l.sigma_v_m,
       l.abs_scale_m,
       l.orientation_deg,
       l.response,
       l.navrank,
       coalesce(st.queried, 0) AS queried,
       coalesce(st.inliers, 0) AS inliers,
       coalesce(st.outliers, 0) AS outliers,
       l.base_tile,
       ST_Force2D(l.position)::geometry(Point, 4326) AS geom
FROM landmarks l
JOIN reference_sources s ON s.id = l.source_id
JOIN descriptor_kinds k ON k.id = l.descriptor_kind
LEFT JOIN landmark_stats st ON st.landmark_id = l.id;
