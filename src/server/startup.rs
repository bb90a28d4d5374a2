//! [`Application`]: builds the service (store, recovery, workers, leases, listener) and runs
//! it until a shutdown future completes. Shared by `powderbed serve` and the tests (port 0).

use crate::server::disk::DiskGuard;
use crate::server::files::DataDir;
use crate::server::hub::{Hub, StopReason};
use crate::server::lease;
use crate::server::memory::{self, JobMemory};
use crate::server::retention::Policy;
use crate::server::routes;
use crate::server::settings::Settings;
use crate::server::state::{AppState, Inner};
use crate::server::store::{DatabaseUrl, JobStore, open_store};
use crate::server::telemetry;
use crate::server::wakeup::Wakeup;
use crate::server::worker::{Executor, Runner, VERSION_GAP, WorkerCtx, WorkerPool};
use anyhow::Context;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::task::JoinHandle;
use tokio::time::Instant;
use tokio_util::sync::CancellationToken;
use uuid::Uuid;

/// A built service, listening, with its workers and lease tasks started.
pub struct Application {
    listener: TcpListener,
    addr: SocketAddr,
    state: AppState,
    pool: WorkerPool,
    /// The lease keeper and reaper and the retention sweep, and what stops them (after the
    /// workers).
    leases: (CancellationToken, Vec<JoinHandle<()>>),
}

impl Application {
    /// Builds the service: every job in a child process of `settings.worker_exe()`.
    pub async fn build(settings: Settings) -> anyhow::Result<Self> {
        Self::build_with(settings, None, None).await
    }

    /// Builds the service with `runner` in place of the engine, run in the worker threads
    /// (tests).
    pub async fn build_with_runner(settings: Settings, runner: Runner) -> anyhow::Result<Self> {
        Self::build_with(settings, Some(runner), None).await
    }

    /// Builds the service with `runner` (default: child processes) and `store` (default: the
    /// one `database_url` names). Tests use this to inject failures.
    pub async fn build_with(
        settings: Settings,
        runner: Option<Runner>,
        store: Option<Arc<dyn JobStore>>,
    ) -> anyhow::Result<Self> {
        let least = crate::budget::least_peak_bytes();
        anyhow::ensure!(
            settings.max_job_memory_bytes() >= least,
            "max_job_memory_mb = {} admits no job: the least a job needs is about {} MB",
            settings.max_job_memory_mb,
            least.div_ceil(1_000_000)
        );
        let memory = JobMemory::resolve(&settings, memory::inherited_address_space())
            .map_err(anyhow::Error::msg)?;
        if memory.lowered {
            tracing::warn!(
                inherited_address_space_bytes = memory.inherited_address_space_bytes,
                max_job_memory_bytes = memory.max_job_memory_bytes,
                configured_bytes = settings.max_job_memory_bytes(),
                "max_job_memory_mb lowered to {} MB to fit the inherited address-space limit \
                 of {} MB (ulimit -v, LimitAS=, prlimit --as); larger jobs are refused",
                memory.max_job_memory_bytes / 1_000_000,
                memory.inherited_address_space_bytes.unwrap_or(0) / 1_000_000
            );
        }
        let data = DataDir::open(&settings.data_dir).with_context(|| {
            format!("data directory {} is not writable", settings.data_dir.display())
        })?;
        let url = DatabaseUrl::parse(&settings.database_url).map_err(anyhow::Error::msg)?;
        let worker_count = settings.worker_count();
        let store: Arc<dyn JobStore> = match store {
            Some(s) => s,
            None => {
                // Each worker holds at most one connection at a time; the rest serve requests
                // and the lease tasks.
                let connections = worker_count as u32 + 4;
                open_store(&url, &settings.data_dir, connections).await.with_context(|| {
                    format!("opening the job store {}", url.display(&settings.data_dir))
                })?
            }
        };
        let replica = if settings.replica_id.is_empty() {
            Uuid::now_v7().to_string()
        } else {
            settings.replica_id.clone()
        };
        tracing::info!(%replica, store = store.kind(), database = %url.display(&settings.data_dir),
            shared = store.is_shared(), "replica starting");
        // Crash recovery: whatever this replica's previous run left running reruns from the
        // start (deterministic engine), unless it has used up its attempts (a job that keeps
        // killing its process). Other replicas' dead jobs are the reaper's, by their leases.
        let recovered = store
            .recover(
                replica.clone(),
                settings.max_attempts,
                VERSION_GAP,
                crate::server::model::now(),
            )
            .await?;
        // Partial results of dead attempts; listed before the live claims are read.
        let listed = data.list_partials().context("cleaning the data directory")?;
        let live = store.live_claims().await?;
        let swept = data.sweep_partials(listed, &live).context("cleaning the data directory")?;
        if recovered.requeued > 0 || recovered.failed > 0 || swept > 0 {
            tracing::info!(
                requeued = recovered.requeued,
                failed = recovered.failed,
                swept,
                "recovered jobs"
            );
        }
        // The quota (and the age) at start-up, before any job runs.
        let retention = Policy::of(&settings).map_err(anyhow::Error::msg)?;
        let expired = crate::server::retention::startup(store.as_ref(), &data, &retention)
            .await
            .context("applying the retention policy")?;
        if expired > 0 {
            tracing::info!(expired, "results removed by the retention policy");
        }
        let hub = Arc::new(Hub::default());
        let workers = Arc::new(WorkerCtx {
            store: store.clone(),
            hub: hub.clone(),
            wake: Wakeup::default(),
            data: data.clone(),
            replica,
            lease: settings.lease(),
            max_attempts: settings.max_attempts,
            limits: memory.limits(&settings),
            executor: match runner {
                Some(r) => Executor::InProcess(r),
                None => Executor::Child {
                    exe: settings.worker_exe().context("locating the powderbed executable")?,
                    address_space_bytes: memory.address_space_bytes,
                },
            },
            max_job_time: (settings.max_job_seconds > 0)
                .then(|| Duration::from_secs(settings.max_job_seconds)),
            threads_per_job: settings.job_threads(),
            disk: DiskGuard {
                dir: settings.data_dir.clone(),
                min_free_bytes: settings.min_free_disk_bytes(),
            },
            retention,
            rt: tokio::runtime::Handle::current(),
            alive: AtomicUsize::new(0),
            busy: AtomicUsize::new(0),
        });
        let pool = WorkerPool::start(workers.clone(), worker_count)?;
        let leases_stop = CancellationToken::new();
        let mut tasks = lease::spawn(workers.clone(), leases_stop.clone());
        tasks.push(crate::server::retention::spawn(workers.clone(), leases_stop.clone()));
        tasks.push(crate::server::study_driver::spawn(
            workers.clone(),
            settings.study_limits(&workers.limits),
            leases_stop.clone(),
        ));
        let leases = (leases_stop, tasks);
        let listener = TcpListener::bind(settings.bind)
            .await
            .with_context(|| format!("binding {}", settings.bind))?;
        let addr = listener.local_addr()?;
        let state = AppState(Arc::new(Inner {
            settings,
            memory,
            store,
            hub,
            data,
            workers,
            worker_count,
            metrics: telemetry::metrics_handle(),
            shed: Arc::default(),
            shutdown: CancellationToken::new(),
            shutting_down: AtomicBool::new(false),
        }));
        Ok(Self { listener, addr, state, pool, leases })
    }

    /// The address it listens on (the real port when built with port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Serves until `shutdown` completes, then stops within `shutdown_deadline_s`: no new
    /// jobs, event streams closed, running jobs stopped and handed back to the queue. With a
    /// shared store that happens at once (another replica can start them now); with SQLite
    /// they are first given until the deadline to finish (they rerun after the restart).
    pub async fn run_until(self, shutdown: impl Future<Output = ()> + Send) -> anyhow::Result<()> {
        let Self { listener, addr, state, pool, leases } = self;
        tracing::info!(%addr, workers = state.worker_count, replica = %state.workers.replica, data_dir = %state.settings.data_dir.display(), "powderbed listening on http://{addr}");
        let token = state.shutdown.clone();
        let app = routes::router(state.clone());
        let server = axum::serve(listener, app)
            .with_graceful_shutdown(async move { token.cancelled().await })
            .into_future();
        let mut server = tokio::spawn(server);
        tokio::select! {
            () = shutdown => {}
            r = &mut server => {
                state.workers.wake.close();
                leases.0.cancel();
                return Err(anyhow::anyhow!("server stopped: {:?}", r));
            }
        }
        let deadline = Instant::now() + Duration::from_secs(state.settings.shutdown_deadline_s);
        tracing::info!(deadline_s = state.settings.shutdown_deadline_s, "shutting down");
        state.shutting_down.store(true, Ordering::SeqCst);
        state.shutdown.cancel();
        state.workers.wake.close();
        if !state.store.is_shared() {
            // Nobody else can run them: let running jobs finish, keeping a margin to stop
            // the rest and exit in time.
            let margin = Duration::from_secs(state.settings.shutdown_deadline_s.min(4)) / 2;
            let stop_at = deadline - margin;
            while state.workers.busy.load(Ordering::SeqCst) > 0 && Instant::now() < stop_at {
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        }
        if state.workers.busy.load(Ordering::SeqCst) > 0 {
            tracing::warn!("stopping running jobs; they are requeued");
        }
        for live in state.hub.running() {
            live.request_stop(StopReason::Shutdown);
        }
        let joined = tokio::task::spawn_blocking(move || pool.join());
        if tokio::time::timeout_at(deadline, joined).await.is_err() {
            tracing::error!("workers did not stop before the deadline");
        }
        // Leases are renewed until every worker has handed its job back.
        leases.0.cancel();
        for h in leases.1 {
            let _ = h.await;
        }
        if tokio::time::timeout_at(
            deadline.max(Instant::now() + Duration::from_millis(200)),
            server,
        )
        .await
        .is_err()
        {
            tracing::warn!("connections still open at the deadline; closing them");
        }
        tracing::info!("stopped");
        Ok(())
    }
}

/// Completes on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {}
        () = term => {}
    }
}
