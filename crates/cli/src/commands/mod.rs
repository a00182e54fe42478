//! One module per `hoverlab` command.

pub mod bench;
pub mod design;
pub mod estimate;
pub mod evaluate;
pub mod identify;
pub mod paper;
pub mod simulate;
pub mod tune;
pub mod vehicle;
