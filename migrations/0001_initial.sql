-- NavMark landmark store, dissertation §3.3 (schema) and §3.5-3.6 (NavRank, refinement).
-- Positions are WGS-84 (EPSG:4326) with ellipsoidal height in Z (eq. 74).

CREATE EXTENSION IF NOT EXISTS postgis;

-- Store-wide settings: one row.
CREATE TABLE store_settings (
  singleton boolean PRIMARY KEY DEFAULT true CHECK (singleton),
  base_zoom smallint NOT NULL DEFAULT 15 CHECK (base_zoom BETWEEN 8 AND 20)
);
INSERT INTO store_settings DEFAULT VALUES;

-- Descriptor kinds; ids match navmark.v1.DescriptorKind. max_response is r_max of eq. 80 over
-- the kind's landmarks, kept so that NavRank of a new source is scaled like the old ones.
CREATE TABLE descriptor_kinds (
  id smallint PRIMARY KEY,
  name text NOT NULL UNIQUE,
  descriptor_bytes integer NOT NULL CHECK (descriptor_bytes > 0),
  distance text NOT NULL CHECK (distance IN ('hamming', 'l2')),
  max_response real NOT NULL DEFAULT 0 CHECK (max_response >= 0)
);
INSERT INTO descriptor_kinds (id, name, descriptor_bytes, distance) VALUES
  (1, 'brisk', 64, 'hamming'),
  (2, 'orb', 32, 'hamming'),
  (3, 'akaze', 61, 'hamming'),
  (4, 'sift', 512, 'l2');

-- Where each ingested image came from. (content, settings) identifies an ingest: running the
-- same one again is a no-op.
CREATE TABLE reference_sources (
  id serial PRIMARY KEY,
  path text NOT NULL,
  content_sha256 text NOT NULL,
  settings_sha256 text NOT NULL,
  settings jsonb NOT NULL,
  descriptor_kind smallint NOT NULL REFERENCES descriptor_kinds (id),
  crs_name text NOT NULL,
  crs_wkt text NOT NULL,
  gsd_m double precision NOT NULL CHECK (gsd_m > 0),
  width_px integer NOT NULL CHECK (width_px > 0),
  height_px integer NOT NULL CHECK (height_px > 0),
  footprint geometry(Polygon, 4326) NOT NULL,
  acquisition_date date,
  landmark_count bigint NOT NULL DEFAULT 0,
  ingested_at timestamptz NOT NULL DEFAULT now(),
  UNIQUE (content_sha256, settings_sha256)
);

-- No foreign keys here on purpose: a per-row RI check would halve the bulk-ingest rate, and
-- only ingestion writes this table, in the same transaction as its reference_sources row.
CREATE TABLE landmarks (
  id bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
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
  descriptor bytea NOT NULL
);
-- "The k best landmarks of a tile": one range scan in NavRank order (§3.4.2).
CREATE INDEX landmarks_tile_rank_idx ON landmarks (descriptor_kind, base_tile, navrank DESC, id);
CREATE INDEX landmarks_position_idx ON landmarks USING gist (position);
CREATE INDEX landmarks_scale_idx ON landmarks (abs_scale_m);
CREATE INDEX landmarks_source_idx ON landmarks (source_id);

-- Flights and their idempotent observation uploads (§3.5.1, eq. 75-79).
CREATE TABLE flights (
  id text PRIMARY KEY,
  created_at timestamptz NOT NULL DEFAULT now()
);
CREATE TABLE upload_batches (
  flight_id text NOT NULL REFERENCES flights (id) ON DELETE CASCADE,
  seq integer NOT NULL CHECK (seq >= 0),
  checksum_sha256 text NOT NULL,
  applied_at timestamptz NOT NULL DEFAULT now(),
  PRIMARY KEY (flight_id, seq)
);
-- Multiplicities m(l, Q), m(l, I), m(l, O) summed over flights.
CREATE TABLE landmark_stats (
  landmark_id bigint PRIMARY KEY REFERENCES landmarks (id) ON DELETE CASCADE,
  queried bigint NOT NULL DEFAULT 0 CHECK (queried >= 0),
  inliers bigint NOT NULL DEFAULT 0 CHECK (inliers >= 0),
  outliers bigint NOT NULL DEFAULT 0 CHECK (outliers >= 0),
  updated_at timestamptz NOT NULL DEFAULT now()
);

-- Position-bias corrections (§3.6.1, §5.5.1): a NED bias applied to the landmarks of a region.
CREATE TABLE position_corrections (
  id serial PRIMARY KEY,
  region geometry(Polygon, 4326) NOT NULL,
  bias_north_m double precision NOT NULL,
  bias_east_m double precision NOT NULL,
  bias_down_m double precision NOT NULL,
  origin text NOT NULL,
  applied_at timestamptz NOT NULL DEFAULT now(),
  undone_at timestamptz
);
