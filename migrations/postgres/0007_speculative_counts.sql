-- A search's speculative trials (done trial units whose answer never became a trial: idle workers ran
-- them ahead of the search's own order, which did not need them) kept as counts on the job row,
-- changed when a trial unit is stored, a trial is stored or a done unit is asked again, so that
-- reading a search job counts nothing. Jobs stored before are counted here once. The twin in the
-- other backend's folder must stay equivalent.
ALTER TABLE jobs ADD COLUMN speculative_trials BIGINT NOT NULL DEFAULT 0;
ALTER TABLE jobs ADD COLUMN speculative_simulations BIGINT NOT NULL DEFAULT 0;
UPDATE jobs SET
    speculative_trials = (SELECT COUNT(*) FROM job_units u
        WHERE u.job_id = jobs.id AND u.kind = 'trial' AND u.status = 'done' AND u.result IS NOT NULL
            AND NOT EXISTS (SELECT 1 FROM trials t WHERE t.job_id = u.job_id AND t.strategy = u.seq)),
    speculative_simulations = (SELECT COALESCE(SUM(u.simulations), 0) FROM job_units u
        WHERE u.job_id = jobs.id AND u.kind = 'trial' AND u.status = 'done' AND u.result IS NOT NULL
            AND NOT EXISTS (SELECT 1 FROM trials t WHERE t.job_id = u.job_id AND t.strategy = u.seq))
WHERE kind = 'search';
