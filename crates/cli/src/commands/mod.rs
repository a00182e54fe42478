//! One module per `hoverlab` command.

pub mod bench;
pub mod completions;
pub mod design;
pub mod estimate;
pub mod evaluate;
pub mod identify;
pub mod man;
pub mod paper;
pub mod robustness;
pub mod simulate;
pub mod tune;
pub mod vehicle;
