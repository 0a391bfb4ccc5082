-- What a job list shows of a completed job's result: its counts and summaries (a region's R_a failures
-- as a number, no cells, boundaries or per-point success probabilities; a search without its trials),
-- written when the job completes, so that a list reads a few hundred bytes per job whatever the
-- results hold. Results stored before this column existed are summarised once when a server starts.
-- The twin in the other backend's folder must stay equivalent.
ALTER TABLE jobs ADD COLUMN summary TEXT;
