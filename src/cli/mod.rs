//! The `run` and `bench` commands. Exit status 0 on success, 2 for a bad job or drops file
//! (with every problem on stderr), 1 for anything else (an unwritable output directory).

mod bench;
mod run;

pub use bench::{BenchArgs, bench};
pub use run::{RunArgs, run};
