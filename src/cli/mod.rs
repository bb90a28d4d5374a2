//! The `run`, `validate`, `export`, `figures` and `bench` commands. Exit status 0 on success, 2 for a bad
//! job, drops file, option or run directory (with every problem on stderr), 1 for anything
//! else (an unwritable output directory).

mod bench;
mod bench_figures;
mod bench_job;
mod export;
mod figures;
mod run;
mod study;
mod validate;

pub use bench::{BenchArgs, bench};
pub use export::{ExportArgs, export, parse_format};
pub use figures::{FigureArgs, FiguresArgs, figures, figures_dir, write_figures};
pub use run::{RunArgs, run};
pub use study::{StudyArgs, study};
pub use validate::{ValidateArgs, validate};
