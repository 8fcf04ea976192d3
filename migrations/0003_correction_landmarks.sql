-- Which landmarks each position correction moved (§3.6.1), so that undoing it moves exactly
-- those back, whatever has been ingested into the region since.
ALTER TABLE position_corrections ADD COLUMN landmarks_moved bigint NOT NULL DEFAULT 0;
CREATE TABLE correction_landmarks (
  correction_id integer NOT NULL REFERENCES position_corrections (id) ON DELETE CASCADE,
  landmark_id bigint NOT NULL,
  PRIMARY KEY (correction_id, landmark_id)
);
