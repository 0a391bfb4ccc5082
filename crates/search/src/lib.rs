//! grasplab-search: filled by the region issue.
