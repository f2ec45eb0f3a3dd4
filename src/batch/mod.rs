//! Batches of cases: one problem file solved many times with some of its
//! numbers replaced per case (from a CSV table or a sweep grid), in parallel,
//! streamed to JSON lines that an interrupted run resumes and shards merge.
//!
//! Uses the NLP (problem paths, building one per case), the optimizer's
//! entry point and the result record; nothing of physics.

mod cases;
mod lines;
mod run;

pub use cases::{Cases, MAX_CASES, Origin, Shard};
pub use lines::{CaseLine, merge, output_target, read_lines, torn_line, write_csv_table};
pub use run::{Batch, BatchOptions, MAX_JOBS, Summary};
