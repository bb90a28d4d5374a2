//! A minimal Server-Sent Events reader over a reqwest byte stream.

use futures_util::StreamExt;
use std::time::Duration;

/// One event.
#[derive(Clone, Debug, Default)]
pub struct Event {
    pub event: String,
    pub id: Option<String>,
    pub data: String,
}

impl Event {
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.data).expect("event data is JSON")
    }
}

/// Reads events from a `text/event-stream` response.
pub struct Reader {
    stream: futures_util::stream::BoxStream<'static, reqwest::Result<Vec<u8>>>,
    buf: String,
    pub comments: usize,
}

impl Reader {
    pub fn new(resp: reqwest::Response) -> Self {
        Self {
            stream: resp.bytes_stream().map(|r| r.map(|b| b.to_vec())).boxed(),
            buf: String::new(),
            comments: 0,
        }
    }

    /// The next event; `None` when the stream ends. Panics if none comes within `wait`.
    pub async fn next(&mut self, wait: Duration) -> Option<Event> {
        loop {
            if let Some(end) = self.buf.find("\n\n") {
                let block: String = self.buf.drain(..end + 2).collect();
                let mut ev = Event { event: "message".into(), ..Default::default() };
                let mut any = false;
                for line in block.lines() {
                    if line.starts_with(':') {
                        self.comments += 1;
                        continue;
                    }
                    let (k, v) = line.split_once(':').unwrap_or((line, ""));
                    let v = v.strip_prefix(' ').unwrap_or(v);
                    match k {
                        "event" => ev.event = v.to_string(),
                        "id" => ev.id = Some(v.to_string()),
                        "data" => {
                            if !ev.data.is_empty() {
                                ev.data.push('\n');
                            }
                            ev.data.push_str(v);
                        }
                        _ => {}
                    }
                    any |= k == "data";
                }
                if any {
                    return Some(ev);
                }
                continue;
            }
            match tokio::time::timeout(wait, self.stream.next()).await {
                Err(_) => panic!("no event within {wait:?}; buffered: {:?}", self.buf),
                Ok(None) => return None,
                Ok(Some(chunk)) => {
                    self.buf.push_str(&String::from_utf8_lossy(&chunk.expect("stream chunk")))
                }
            }
        }
    }

    /// Every event until the stream ends.
    pub async fn collect(&mut self, wait: Duration) -> Vec<Event> {
        let mut out = Vec::new();
        while let Some(e) = self.next(wait).await {
            out.push(e);
        }
        out
    }
}
