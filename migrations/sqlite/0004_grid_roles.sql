-- Issue 12, item 4: the R_g of a finished search's optimum is computed once, on the first request
-- that needs it (GET /api/searches/{id}/optimum or /strategy-plot), and stored beside the grids the
-- search itself made. `role` tells them apart: `robustness` grids are the search's own tie-breaking
-- R_g, replayed into it; an `optimum` grid is a stored answer, never told to the search. The twin in
-- the other backend's folder must stay equivalent.
ALTER TABLE grids ADD COLUMN role TEXT NOT NULL DEFAULT 'robustness';
