//! The use cases of the service, written once for every caller: the HTTP handlers translate a
//! request into a command here and the answer back, and decide nothing themselves.
//!
//! [`submit`] queues a job of any kind: each kind's document is validated once, its cost checked
//! against the job budget ([`Budget`]), and the document stored as it was validated, so that the
//! workers that parse it again read the same text. [`jobs`] holds the commands on a stored job:
//! cancel, delete, switch a search's oracle; [`mod@bench`] records a bench's answer to a search's proposal.

pub mod bench;
mod error;
pub mod jobs;
pub mod limits;
pub mod request_cost;
pub mod submit;

pub use error::AppError;
pub use limits::MAX_NAME_CHARS;
pub use request_cost::SimulationBudget;
pub use submit::{Accepted, Budget, Submission};
