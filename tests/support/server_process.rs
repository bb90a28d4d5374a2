//! The built binary as a server child process (`powderbed serve`) on a free loopback port,
//! its stderr collected. [`Drop`] kills it, so a failing test never leaves one running.

use crate::support::{PATIENCE, Service, powderbed_exe};
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

/// A running `powderbed serve` child process.
pub struct ServerProcess {
    /// Names it in assertion messages (and, for a replica, in the store).
    pub name: String,
    child: Child,
    pub base: String,
    pub client: reqwest::Client,
    log: Arc<Mutex<Vec<String>>>,
}

impl ServerProcess {
    /// Starts `powderbed serve` on a free loopback port with `data_dir`, `args` after it,
    /// one worker, a 5 s shutdown deadline and JSON logs at `info`; `env` adds or overrides
    /// settings. Reads the address from its log.
    pub fn start(name: &str, data_dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Self {
        Self::spawn(name, Self::command(&[], data_dir, args, env))
    }

    /// The command [`ServerProcess::start`] runs, the binary run by `under` if it is not
    /// empty (a program and its arguments before the binary's path: `prlimit --as=N --`).
    /// No settings file is read (`POWDERBED_CONFIG` empty) unless `env` names one.
    pub fn command(
        under: &[&str],
        data_dir: &Path,
        args: &[&str],
        env: &[(&str, &str)],
    ) -> Command {
        let bin = powderbed_exe();
        let mut cmd = match under.split_first() {
            None => Command::new(bin),
            Some((program, rest)) => {
                let mut c = Command::new(program);
                c.args(rest).arg(bin);
                c
            }
        };
        cmd.args(["serve", "--bind", "127.0.0.1:0", "--data-dir"])
            .arg(data_dir)
            .args(args)
            .env("POWDERBED_CONFIG", "")
            .env("POWDERBED_WORKERS", "1")
            .env("POWDERBED_SHUTDOWN_DEADLINE_S", "5")
            .env("POWDERBED_LOG_FORMAT", "json")
            .env("POWDERBED_MIN_FREE_DISK_MB", "16")
            .env("RUST_LOG", "info")
            .envs(env.iter().copied())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        cmd
    }

    /// Spawns `cmd` (from [`ServerProcess::command`], perhaps changed) and reads the
    /// address from its log.
    pub fn spawn(name: &str, mut cmd: Command) -> Self {
        let mut child = cmd.spawn().expect("the binary starts");
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = mpsc::channel();
        let log = Arc::new(Mutex::new(Vec::<String>::new()));
        let lines = log.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(rest) = line.split("listening on http://").nth(1) {
                    let addr: String = rest
                        .chars()
                        .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == ':')
                        .collect();
                    let _ = tx.send(addr);
                }
                lines.lock().unwrap().push(line);
            }
        });
        let addr = rx.recv_timeout(PATIENCE).unwrap_or_else(|e| {
            let _ = child.kill();
            panic!(
                "{name} did not log its address ({e}); its log:\n{}",
                log.lock().unwrap().join("\n")
            )
        });
        ServerProcess {
            name: name.to_string(),
            child,
            base: format!("http://{addr}"),
            client: reqwest::Client::builder().no_proxy().build().unwrap(),
            log,
        }
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.base.rsplit(':').next().unwrap().parse().unwrap()
    }

    /// The result files served for job `id` equal those `powderbed run` wrote into `out`
    /// (the summary up to its timing fields).
    pub async fn assert_serves_run(&self, id: &str, out: &Path) {
        for (path, file) in [
            ("packing", "packing.csv"),
            ("porosity", "porosity.json"),
            ("porosity?f=csv&axis=z", "porosity_z.csv"),
            ("porosity?f=csv&axis=x", "porosity_x.csv"),
        ] {
            let served = self.get(&format!("/jobs/{id}/results/{path}")).await;
            let served = served.bytes().await.unwrap();
            let written = std::fs::read(out.join(file)).unwrap();
            let on = &self.name;
            assert!(served == written, "job {id}: {path} on {on} differs from `powderbed run`");
        }
        let mut served = self.get_json(&format!("/jobs/{id}/results")).await["summary"].clone();
        let mut written: Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        for v in [&mut served, &mut written] {
            v.as_object_mut().unwrap().remove("elapsed_s");
            v.as_object_mut().unwrap().remove("spheres_per_s");
            v.as_object_mut().unwrap().remove("timings_s");
        }
        assert_eq!(served, written, "job {id}: summary");
    }

    /// SIGKILL, as the out-of-memory killer or a lost machine would; waits for the exit.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// SIGTERM (a graceful shutdown); waits for the exit, at most `within`.
    pub fn terminate(&mut self, within: Duration) -> std::process::ExitStatus {
        let pid = self.child.id().to_string();
        assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
        self.wait_exit(within)
    }

    /// Waits for the process to exit by itself, at most `within`.
    pub fn wait_exit(&mut self, within: Duration) -> std::process::ExitStatus {
        let t = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s;
            }
            assert!(t.elapsed() < within, "{} did not exit within {within:?}", self.name);
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Every log line so far (JSON).
    pub fn log(&self) -> Vec<String> {
        self.log.lock().unwrap().clone()
    }

    /// The log lines (parsed) whose message is `msg`.
    pub fn events(&self, msg: &str) -> Vec<Value> {
        self.log()
            .iter()
            .filter_map(|l| serde_json::from_str::<Value>(l).ok())
            .filter(|v| v["fields"]["message"] == msg)
            .collect()
    }
}

impl Service for ServerProcess {
    fn base(&self) -> &str {
        &self.base
    }
    fn client(&self) -> &reqwest::Client {
        &self.client
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn poll_every(&self) -> Duration {
        Duration::from_millis(50)
    }
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        self.kill();
    }
}
