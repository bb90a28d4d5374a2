//! One job on many cores: the scheduler that runs the serial engine's descents side by side
//! and keeps its result bit for bit.
//!
//! A descent is a pure function of the bed as it stands and of its drop (contract v3 keys a
//! drop's tie-break draws by its index), so the job runs in *batches*:
//! 1. the bed frozen, the next `B` drops (drawn in order, as the serial loop draws them)
//!    are descended on `T` threads against it, each descent recording its grid queries
//!    ([`Query`]: box, reach) and the [`Region`] they span (its coordination query
//!    included);
//! 2. one thread commits them in drop order, exactly as the serial loop does (layer-height
//!    stop, progress and cancellation before each drop). A speculative descent is kept only
//!    if no sphere committed after its snapshot (earlier in the same batch) lies in a column
//!    one of its queries visited within the reach of one of them; otherwise it is computed
//!    again against the bed as it now stands (a *conflict*).
//!
//! **Why the kept descents are exact.** A grid query visits, on each level, the columns
//! that overlap its box grown by its reach and by the level's largest radius `R_k`, and in
//! each column the entries within its heights; its closure drops at once, without any
//! effect, a sphere farther from the box than the two radii (the arcs, `arc_events`), than
//! the two radii and the contact prefilter (the falls, `fall`: their box is the line from
//! the start down to the landing point; a sphere met below it cannot raise the landing, and
//! the query visits every sphere its closure could keep wherever its bands fall, so that a
//! farther sphere cannot change what it finds: `HGrid::for_each_below_line`), or than the
//! two radii and the coordination gap (`touching`). A newer sphere can change a
//! descent only if it is put into a column a query visits and within its reach, or raises
//! an `R_k` (or fills an empty level). The column is tested laterally, on the newer
//! sphere's level, against the column ranges of the union of the descent's query boxes
//! ([`HGrid::visit_ranges`]: a superset of the columns the queries visited, wrapped on a
//! periodic bed), then the reach of each query ([`reaches`], with a margin); a raised
//! `R_k` makes every later descent of the batch a conflict.
//!
//! **Threads.** `T - 1` workers live for the whole run (`std::thread::scope`); the calling
//! thread draws the drops, descends its share and commits. The bed sits in a `RwLock`: the
//! descents read it together, the commit writes it alone. The commit keeps only what the
//! next descents read or the loop's checks need (the grid, the surface, the statistics);
//! the sphere records and their neighbours' contact counts are written by the first worker
//! of the next batch while the others descend ([`Recording`]); each descent reads its drop's
//! diameter off the distribution and brings the conflict test's inputs worked out (its
//! tiles, its columns, its own column). A batch starts by bumping an epoch, which workers
//! wait for by spinning briefly, then yielding, then parking; the drops are claimed one at
//! a time from an atomic counter, so a slow descent holds up no thread. `B` adapts to the
//! conflicts: about one or two a batch (see `schedule`).
//!
//! The files: `schedule` (the threads and the batches: draw, descend, commit),
//! `speculation` (one descent against the frozen bed, with what the conflict test reads of
//! it) and `conflicts` (that test: the tiles and stamps of the spheres committed in a batch,
//! and [`reaches`]).
//!
//! [`HGrid::visit_ranges`]: crate::engine::grid::HGrid::visit_ranges
//! [`Query`]: crate::engine::query_record::Query
//! [`Region`]: crate::engine::query_record::Region
//! [`Recording`]: schedule::Recording
//! [`reaches`]: conflicts::reaches

mod conflicts;
mod schedule;
mod speculation;

pub(super) use schedule::deposit;
