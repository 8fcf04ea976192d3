-- How far one reference source places the ground from another where their footprints overlap
-- (`navmark db compare-sources`): the registration of one year's orthoimage against another's,
-- which no landmark's own sigma holds because every landmark of a source shares it. One row per
-- ordered pair (source_a < source_b), the latest measurement; offsets are source_b's position of
-- the same ground minus source_a's, north and east, m.
CREATE TABLE source_offsets (
  source_a integer NOT NULL REFERENCES reference_sources (id),
  source_b integer NOT NULL REFERENCES reference_sources (id),
  samples integer NOT NULL CHECK (samples >= 0),        -- source_a's templates correlated
  matched integer NOT NULL CHECK (matched >= 0 AND matched <= samples),
  offset_north_m double precision NOT NULL,             -- median over the matched templates
  offset_east_m double precision NOT NULL,
  sigma_north_m double precision NOT NULL CHECK (sigma_north_m >= 0),  -- of the median
  sigma_east_m double precision NOT NULL CHECK (sigma_east_m >= 0),
  spread_north_m double precision NOT NULL CHECK (spread_north_m >= 0),  -- template to template
  spread_east_m double precision NOT NULL CHECK (spread_east_m >= 0),
  measured_at timestamptz NOT NULL DEFAULT now(),
  PRIMARY KEY (source_a, source_b),
  CHECK (source_a < source_b)
);
