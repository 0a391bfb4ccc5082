//! # grasplab-search
//!
//! Planning on top of `grasplab-sim`, as in sections IV and V of the seed paper:
//!
//! - [`agreement`]: confusion matrices between two verdicts on the same poses (Fig. 14);
//! - [`calibration`]: the fingertip friction that explains bench trials, with its confidence set;
//! - [`certify`]: a region's time step certified: its boundary and R_a re-simulated at finer steps
//!   until two successive steps agree;
//! - [`lattice`]: lattices of initial poses over (x, y) and (x, y, theta), aligned to the origin;
//! - [`region`]: the permissible initial pose error region R_g — the outcome from every lattice point,
//!   fully or by adaptive refinement, in parallel and deterministically;
//! - [`robust`]: R_g under every model of a set (a calibration's confidence set): success probabilities;
//! - [`ra`]: the error region R_a to absorb and its lattice points, likeliest failures first;
//! - [`coverage`]: the constraint R_a ⊆ R_g, stopping at the first failure when only the verdict counts;
//! - [`boundary`]: the boundary of R_g as polylines (marching squares);
//! - [`strategy`]: strategy spaces and the motion templates they fill in;
//! - [`search`]: the optimal robust strategy by ask/tell search (exhaustive, random, eq. (10), active);
//! - [`design`]: one hand for a family of parts, certified with bounds and pruning over hand × part searches;
//! - [`noda`]: the estimation models behind eq. (10).
//!
//! Like the simulator it is pure: no I/O, clock or global state; cancellation and progress come in
//! through [`region::Control`].

pub mod agreement;
pub mod boundary;
pub mod calibration;
pub mod certify;
pub mod coverage;
pub mod design;
pub mod lattice;
pub mod noda;
pub mod ra;
pub mod region;
pub mod robust;
pub mod search;
pub mod strategy;

pub use lattice::{Axis, Lattice};
pub use ra::ErrorRegion;
pub use region::{Cancelled, Control, Method, Region, RegionStats, evaluate, evaluate_range, no_control};
