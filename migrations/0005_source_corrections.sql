-- Position corrections scoped to one reference source (§3.6.1, §5.5.1): a calibration flight
-- estimates one bias per source, and applying it must move that source's landmarks only.
-- Each moved landmark's position and base tile before the correction are kept, so that undo
-- restores them bit for bit (shifting back by +b in a frame moved by -b would not).
ALTER TABLE position_corrections ADD COLUMN source_id integer REFERENCES reference_sources (id);
ALTER TABLE correction_landmarks ADD COLUMN old_position geometry(PointZ, 4326);
ALTER TABLE correction_landmarks ADD COLUMN old_base_tile bigint;
