-- Concurrent uploads, recomputes, corrections and ingests without deadlocks: every writer of
-- tile_versions locks its rows in base-tile order, so two transactions that share tiles wait
-- for each other in one order and never in a cycle.
CREATE OR REPLACE FUNCTION navmark_bump_tile_versions() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
  IF TG_OP = 'INSERT' THEN
    INSERT INTO tile_versions (base_tile)
      SELECT DISTINCT base_tile FROM new_rows ORDER BY base_tile
      ON CONFLICT (base_tile) DO UPDATE SET version = tile_versions.version + 1;
  ELSIF TG_OP = 'UPDATE' THEN
    INSERT INTO tile_versions (base_tile)
      SELECT t FROM (SELECT base_tile FROM new_rows UNION SELECT base_tile FROM old_rows) u(t)
      ORDER BY t
      ON CONFLICT (base_tile) DO UPDATE SET version = tile_versions.version + 1;
  ELSE
    INSERT INTO tile_versions (base_tile)
      SELECT DISTINCT base_tile FROM old_rows ORDER BY base_tile
      ON CONFLICT (base_tile) DO UPDATE SET version = tile_versions.version + 1;
  END IF;
  RETURN NULL;
END $$;

-- A batch's seq is a uint32 on the wire: every value of it must be storable.
ALTER TABLE upload_batches ALTER COLUMN seq TYPE bigint;

-- The key that authenticates region-stream resume tokens. In the store, so that every server
-- over it shares the key and a token resumes on any of them. From pg_strong_random (through
-- gen_random_uuid): 32 bytes, of which 244 bits are random.
CREATE TABLE server_secrets (
  name text PRIMARY KEY,
  secret bytea NOT NULL CHECK (length(secret) >= 16)
);
INSERT INTO server_secrets (name, secret) VALUES ('resume_token_key',
  decode(replace(gen_random_uuid()::text || gen_random_uuid()::text, '-', ''), 'hex'));
