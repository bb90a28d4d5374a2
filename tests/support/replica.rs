//! A replica: the built binary as a server against a PostgreSQL database and a data
//! directory shared with the other replicas, under a short lease.

use crate::support::server_process::ServerProcess;
use std::ops::{Deref, DerefMut};
use std::path::Path;

/// Lease of the replicas in tests: short, so takeovers happen within seconds.
pub const TEST_LEASE_S: &str = "2";

/// A running replica; everything else is its [`ServerProcess`] (which kills it on drop).
pub struct Replica(ServerProcess);

impl Replica {
    /// Starts replica `name` on `database_url` with `data_dir` (shared), one worker, the
    /// test lease, JSON logs; `env` adds or overrides settings.
    pub fn start(name: &str, database_url: &str, data_dir: &Path, env: &[(&str, &str)]) -> Self {
        let replica = [("POWDERBED_LEASE_S", TEST_LEASE_S), ("POWDERBED_REPLICA_ID", name)];
        let env: Vec<(&str, &str)> = replica.into_iter().chain(env.iter().copied()).collect();
        let args = ["--database-url", database_url];
        Replica(ServerProcess::start(name, data_dir, &args, &env))
    }
}

impl Deref for Replica {
    type Target = ServerProcess;
    fn deref(&self) -> &ServerProcess {
        &self.0
    }
}

impl DerefMut for Replica {
    fn deref_mut(&mut self) -> &mut ServerProcess {
        &mut self.0
    }
}
