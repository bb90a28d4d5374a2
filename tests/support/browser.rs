//! A headless Chromium for the page's tests, driven over WebDriver (fantoccini) through a
//! chromedriver this fixture starts on a free loopback port. [`Browser::start`] returns
//! `None`, after writing [`SKIPPED`] straight to stderr, on a machine without the Debian
//! packages `chromium` and `chromium-driver`; `.ci/run` installs them, and sets
//! `POWDERBED_REQUIRE_FIXTURES=1`, under which a missing browser fails the test instead.
//!
//! Chromium runs as the machine's notes ask for a root user on a closed network (no
//! sandbox, no background networking, a fresh profile directory) and draws WebGL with
//! SwiftShader (`--enable-unsafe-swiftshader --use-angle=swiftshader`). Its console is read
//! back through chromedriver's log (`goog:loggingPrefs`), so a test can assert that the page
//! logged no error. [`Drop`] ends the WebDriver session (chromedriver then quits Chromium),
//! kills chromedriver's process group (Chromium is in it) and removes the profile.

use fantoccini::wd::WebDriverCompatibleCommand;
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub const CHROMIUM: &str = "/usr/bin/chromium";
pub const CHROMEDRIVER: &str = "/usr/bin/chromedriver";
/// Written by every browser test on a machine without the packages.
pub const SKIPPED: &str = "SKIPPED: browser tests need the Debian packages chromium and \
                           chromium-driver (apt-get install -y --no-install-recommends chromium \
                           chromium-driver)";
/// Longest a browser test waits for anything the page shows.
pub const PATIENCE: Duration = Duration::from_secs(90);

/// A browser window, 1280 x 800 unless resized.
pub struct Browser {
    pub client: Client,
    driver: Child,
    port: u16,
    session: String,
    _profile: tempfile::TempDir,
}

/// chromedriver's log of the browser's console (`POST /session/{id}/se/log`).
#[derive(Debug)]
struct BrowserLog;

impl WebDriverCompatibleCommand for BrowserLog {
    fn endpoint(
        &self,
        base: &url::Url,
        session: Option<&str>,
    ) -> Result<url::Url, url::ParseError> {
        base.join(&format!("session/{}/se/log", session.unwrap_or_default()))
    }
    fn method_and_body(&self, _: &url::Url) -> (http::Method, Option<String>) {
        (http::Method::POST, Some(r#"{"type":"browser"}"#.into()))
    }
}

impl Browser {
    /// Starts chromedriver and one Chromium session, or says loudly why not.
    pub async fn start() -> Option<Browser> {
        if !std::path::Path::new(CHROMIUM).exists() || !std::path::Path::new(CHROMEDRIVER).exists()
        {
            super::missing_fixture(SKIPPED);
            return None;
        }
        let port = super::free_port();
        let driver = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .arg("--allowed-ips=127.0.0.1")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("chromedriver starts");
        let profile = tempfile::tempdir().unwrap();
        let args = [
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--use-angle=swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-crash-reporter",
            "--disable-breakpad",
            "--disable-dev-shm-usage",
            "--window-size=1280,800",
            &format!("--user-data-dir={}", profile.path().display()),
        ];
        let caps = json!({
            "browserName": "chrome",
            "goog:loggingPrefs": {"browser": "ALL"},
            "goog:chromeOptions": {"binary": CHROMIUM, "args": args},
        });
        let Value::Object(caps) = caps else { unreachable!() };
        let url = format!("http://127.0.0.1:{port}");
        let t = Instant::now();
        let client = loop {
            let connector = hyper_util::client::legacy::connect::HttpConnector::new();
            match ClientBuilder::new(connector).capabilities(caps.clone()).connect(&url).await {
                Ok(c) => break c,
                Err(e) => {
                    assert!(t.elapsed() < Duration::from_secs(30), "no WebDriver session: {e}");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
            }
        };
        let session = client.session_id().await.ok().flatten().unwrap_or_default();
        let mut b = Browser { client, driver, port, session, _profile: profile };
        b.resize(1280, 800).await;
        Some(b)
    }

    /// Sets the viewport (not the window) to `w` x `h` CSS pixels.
    pub async fn resize(&mut self, w: u32, h: u32) {
        self.client.set_window_size(w, h).await.unwrap();
        let inner = self.eval("return [innerWidth, innerHeight]").await;
        let (iw, ih) =
            (inner[0].as_u64().unwrap_or(0) as u32, inner[1].as_u64().unwrap_or(0) as u32);
        if (iw, ih) != (w, h) && iw > 0 {
            self.client.set_window_size(2 * w - iw, 2 * h - ih).await.unwrap();
        }
    }

    pub async fn goto(&self, url: &str) {
        self.client.goto(url).await.unwrap();
    }

    /// Runs `script` (a function body; `arguments` are `args`) in the page.
    pub async fn eval_with(&self, script: &str, args: Vec<Value>) -> Value {
        self.client.execute(script, args).await.unwrap_or_else(|e| panic!("{script}: {e}"))
    }

    /// Runs `script` with `done` bound to the callback that returns its value.
    pub async fn eval_async(&self, script: &str) -> Value {
        let body = format!("const done = arguments[arguments.length - 1]; {script}");
        self.client.execute_async(&body, vec![]).await.unwrap_or_else(|e| panic!("{script}: {e}"))
    }

    pub async fn eval(&self, script: &str) -> Value {
        self.eval_with(script, vec![]).await
    }

    /// Waits until `script` returns a truthy value and returns it; panics after [`PATIENCE`]
    /// with `what` and the last value.
    pub async fn until(&self, what: &str, script: &str) -> Value {
        let t = Instant::now();
        loop {
            let v = self.client.execute(script, vec![]).await.unwrap_or(Value::Null);
            let truthy = match &v {
                Value::Null => false,
                Value::Bool(b) => *b,
                Value::String(s) => !s.is_empty(),
                Value::Number(n) => n.as_f64() != Some(0.0),
                _ => true,
            };
            if truthy {
                return v;
            }
            if t.elapsed() > PATIENCE {
                let body = self.eval("return document.body.innerText").await;
                panic!(
                    "waited {PATIENCE:?} for {what}: last {v}; the page:\n{}",
                    body.as_str().unwrap_or("")
                );
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// Waits until the job page shows `n` figures, each loaded (an image with a natural
    /// width); panics after [`PATIENCE`] naming `what`.
    pub async fn until_figures(&self, what: &str, n: usize) -> Value {
        let script = format!(
            "const im = [...document.querySelectorAll('#figures img')]; \
             return im.length === {n} && im.every(i => i.complete && i.naturalWidth > 0)"
        );
        self.until(what, &script).await
    }

    /// Waits until the 3D view has drawn a frame; panics after [`PATIENCE`] naming `what`.
    pub async fn until_viewer(&self, what: &str) -> Value {
        self.until(what, "return window.powderbedViewer && powderbedViewer.frames > 0").await
    }

    /// The element `css`, waiting for it.
    pub async fn find(&self, css: &str) -> fantoccini::elements::Element {
        self.client
            .wait()
            .at_most(PATIENCE)
            .for_element(Locator::Css(css))
            .await
            .unwrap_or_else(|e| panic!("no element {css}: {e}"))
    }

    pub async fn click(&self, css: &str) {
        self.find(css).await.click().await.unwrap_or_else(|e| panic!("click {css}: {e}"));
    }

    /// Replaces the value of the input `css` by typing `text` (as a person would).
    pub async fn type_into(&self, css: &str, text: &str) {
        let el = self.find(css).await;
        el.clear().await.unwrap();
        el.send_keys(text).await.unwrap();
    }

    pub async fn text(&self, css: &str) -> String {
        self.find(css).await.text().await.unwrap()
    }

    /// A PNG of the element `css`.
    pub async fn screenshot(&self, css: &str) -> Vec<u8> {
        self.find(css).await.screenshot().await.unwrap()
    }

    /// A PNG of the whole page (the full document height, at the window's width).
    pub async fn full_page_screenshot(&mut self) -> Vec<u8> {
        let (w, h) = {
            let v = self.eval("return [innerWidth, document.documentElement.scrollHeight]").await;
            (v[0].as_u64().unwrap() as u32, v[1].as_u64().unwrap() as u32)
        };
        self.resize(w, h).await;
        tokio::time::sleep(Duration::from_millis(300)).await;
        self.client.screenshot().await.unwrap()
    }

    /// The browser's console since the last call: (level, source, message).
    pub async fn console(&self) -> Vec<(String, String, String)> {
        let v = self.client.issue_cmd(BrowserLog).await.unwrap_or(Value::Null);
        v.as_array()
            .into_iter()
            .flatten()
            .map(|e| {
                let s = |k: &str| e[k].as_str().unwrap_or("").to_string();
                (s("level"), s("source"), s("message"))
            })
            .collect()
    }

    /// Asserts that the console holds no error, but for failed requests whose status is one
    /// of `expected` (Chromium logs every 4xx answer to a `fetch` as an error of source
    /// `network`: a 401 the page shows, a 422 it places beside its fields).
    pub async fn assert_no_console_errors(&self, expected: &[u16]) {
        let errors: Vec<_> = self
            .console()
            .await
            .into_iter()
            .filter(|(level, source, message)| {
                level == "SEVERE"
                    && !(source == "network"
                        && expected.iter().any(|s| message.contains(&format!("status of {s} "))))
            })
            .collect();
        assert!(errors.is_empty(), "console errors: {errors:#?}");
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        // End the session (chromedriver quits Chromium), then kill whatever is left of
        // chromedriver's process group, Chromium's processes included.
        if !self.session.is_empty()
            && let Ok(mut s) = std::net::TcpStream::connect(("127.0.0.1", self.port))
        {
            let _ = s.set_read_timeout(Some(Duration::from_secs(5)));
            let req = format!(
                "DELETE /session/{} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Length: 0\r\nConnection: close\r\n\r\n",
                self.session, self.port
            );
            if s.write_all(req.as_bytes()).is_ok() {
                let mut sink = Vec::new();
                let _ = s.read_to_end(&mut sink);
            }
        }
        let pgid = self.driver.id();
        let _ = Command::new("kill")
            .args(["-KILL", "--", &format!("-{pgid}")])
            .stderr(Stdio::null())
            .status();
        let _ = self.driver.wait();
    }
}

/// Distinct colours in a PNG (RGB(A) 8-bit), capped at `cap`.
pub fn distinct_colours(png_bytes: &[u8], cap: usize) -> usize {
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let mut seen = std::collections::HashSet::new();
    for px in buf[..info.buffer_size()].chunks(channels) {
        seen.insert(px[..3.min(channels)].to_vec());
        if seen.len() >= cap {
            break;
        }
    }
    seen.len()
}
