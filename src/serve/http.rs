//! The explorer's HTTP face (axum on a one-thread tokio runtime): the embedded page, `GET /api/index`, `POST /api/model`
//! (a model's sliders), `POST /api/view` (a view's numbers), `POST /api/save` (a view as `.npy`,
//! EXR or PNG) and `GET /api/status` (what the device is doing).
//!
//! The runtime's thread accepts and answers what needs no device (the page, the status); the
//! caller's thread owns the device and takes the device's work from a queue, each job with the
//! channel its answer goes back on. Before it evaluates, it takes
//! every request waiting and drops each view request that a newer one from the same page and
//! view supersedes ([`coalesce`]): a slider dragged past ten positions while one evaluation runs
//! costs one more evaluation, not ten.

use std::collections::{HashMap, VecDeque};
use std::net::SocketAddr;
use std::sync::{Arc, Condvar, Mutex};

use axum::Router;
use axum::body::Bytes;
use axum::extract::{Path as UrlPath, RawQuery, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::Serialize;

use super::api::{Explorer, ModelReq, ViewKind, ViewReq, ViewResp, view_shape, view_values};
use crate::error::{Error, Result};

/// Largest request body read (a view request is a few hundred bytes).
pub const MAX_BODY: usize = 1 << 20;

/// What the device is doing, for `GET /api/status`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Status {
    /// The work in progress, if any.
    pub busy: Option<String>,
    /// Requests answered.
    pub answered: u64,
    /// View requests dropped because a newer one superseded them.
    pub superseded: u64,
}

/// An answer: status, content type, an attachment's file name, the bytes.
#[derive(Clone, Debug)]
pub struct Reply {
    /// HTTP status.
    pub code: u16,
    /// Content type.
    pub ctype: &'static str,
    /// A download's file name.
    pub attachment: Option<String>,
    /// The body.
    pub body: Vec<u8>,
}

impl Reply {
    fn json(code: u16, body: &impl Serialize) -> Reply {
        Reply {
            code,
            ctype: "application/json",
            attachment: None,
            body: serde_json::to_vec(body).unwrap_or_else(|_| b"{}".to_vec()),
        }
    }

    /// A one-line error: `{"error": "..."}`.
    fn error(code: u16, msg: &str) -> Reply {
        let line = msg.lines().next().unwrap_or(msg);
        Reply::json(code, &serde_json::json!({ "error": line }))
    }
}

impl IntoResponse for Reply {
    fn into_response(self) -> Response {
        let code = StatusCode::from_u16(self.code).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let mut r = (
            code,
            [
                (header::CONTENT_TYPE, self.ctype.to_string()),
                (header::CACHE_CONTROL, "no-store".to_string()),
            ],
            self.body,
        )
            .into_response();
        if let Some(name) = self.attachment
            && let Ok(v) = format!("attachment; filename=\"{name}\"").parse()
        {
            r.headers_mut().insert(header::CONTENT_DISPOSITION, v);
        }
        r
    }
}

/// A request waiting for the device, and where its answer goes.
pub struct Job {
    /// What it asks.
    pub work: Work,
    reply: tokio::sync::oneshot::Sender<Reply>,
}

/// The device's kinds of work.
#[derive(Clone, Debug, PartialEq)]
pub enum Work {
    /// A model's sliders.
    Model(ModelReq),
    /// A view's numbers.
    View(ViewReq),
    /// A view written as a file: `npy`, `exr` or `png`.
    Save(ViewReq, String),
}

impl Work {
    /// The key a newer request supersedes an older one by: the page and the view (a save is
    /// never dropped).
    fn key(&self) -> Option<(String, ViewKind)> {
        match self {
            Work::View(v) => Some((v.client.clone(), v.view)),
            _ => None,
        }
    }
}

/// Splits waiting work into what to do, in arrival order, and what a newer view request from the
/// same page and view supersedes (a larger `seq`; the later arrival at equal ones).
///
/// ```
/// use vkbrdf::serve::api::{ModelReq, ViewKind, ViewReq};
/// use vkbrdf::serve::http::{Work, coalesce};
/// let at = |seq| {
///     let mut r = ViewReq::new(ViewKind::Polar, vec![ModelReq { spec: "ue4".into(), set: vec![] }]);
///     r.seq = seq;
///     Work::View(r)
/// };
/// let (keep, dropped) = coalesce(vec![at(1), at(3), at(2)]);
/// assert_eq!((keep, dropped), (vec![1], vec![0, 2]));
/// ```
pub fn coalesce(work: Vec<Work>) -> (Vec<usize>, Vec<usize>) {
    let mut newest: HashMap<(String, ViewKind), (u64, usize)> = HashMap::new();
    for (i, w) in work.iter().enumerate() {
        if let (Some(k), Work::View(v)) = (w.key(), w) {
            let e = newest.entry(k).or_insert((v.seq, i));
            if v.seq >= e.0 {
                *e = (v.seq, i);
            }
        }
    }
    let (mut keep, mut dropped) = (Vec::new(), Vec::new());
    for (i, w) in work.iter().enumerate() {
        match w.key() {
            Some(k) if newest[&k].1 != i => dropped.push(i),
            _ => keep.push(i),
        }
    }
    (keep, dropped)
}

/// What the accepting side hands the worker: the jobs, and whether no more come.
#[derive(Default)]
struct Pending {
    jobs: VecDeque<Job>,
    stopped: bool,
}

type Queue = Arc<(Mutex<Pending>, Condvar)>;

/// The state the handlers share.
#[derive(Clone)]
struct Shared {
    queue: Queue,
    status: Arc<Mutex<Status>>,
    index: Arc<Vec<u8>>,
    quit: Arc<tokio::sync::Notify>,
}

impl Shared {
    /// Marks the queue finished: the worker answers what is queued, then returns.
    fn stop(&self) {
        let (q, cv) = &*self.queue;
        if let Ok(mut q) = q.lock() {
            q.stopped = true;
        }
        cv.notify_all();
    }
}

/// The explorer's server, bound and not yet serving.
pub struct Explore {
    listener: std::net::TcpListener,
}

/// The status code of a library error: the request's fault (4xx) or the server's (500).
fn code_of(e: &Error) -> u16 {
    match e {
        Error::Invalid(_) | Error::OverBudget(_) => 400,
        Error::Shader { .. } => 422,
        _ => 500,
    }
}

impl Explore {
    /// Binds `addr` (port 0: any free port).
    pub fn bind(addr: SocketAddr) -> Result<Explore> {
        let listener = std::net::TcpListener::bind(addr)
            .map_err(|e| Error::invalid(format!("cannot listen on {addr}: {e}")))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| Error::invalid(format!("cannot listen on {addr}: {e}")))?;
        Ok(Explore { listener })
    }

    /// The address it listens on.
    pub fn addr(&self) -> Option<SocketAddr> {
        self.listener.local_addr().ok()
    }

    /// Serves until `POST /api/quit` (which a page never sends; tests and scripts do), doing the
    /// device's work on this thread.
    pub fn serve(self, explorer: &mut Explorer<'_>) -> Result<()> {
        let shared = Shared {
            queue: Arc::new((Mutex::new(Pending::default()), Condvar::new())),
            status: Arc::new(Mutex::new(Status::default())),
            index: Arc::new(serde_json::to_vec(&explorer.index()).unwrap_or_default()),
            quit: Arc::new(tokio::sync::Notify::new()),
        };
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_io()
            .build()
            .map_err(|e| Error::invalid(format!("cannot start the server's runtime: {e}")))?;
        let listener = self.listener;
        let net = {
            let shared = shared.clone();
            std::thread::spawn(move || -> std::result::Result<(), String> {
                let (app, quit) = (router(shared.clone()), shared.quit.clone());
                let result = rt.block_on(async move {
                    let listener =
                        tokio::net::TcpListener::from_std(listener).map_err(|e| e.to_string())?;
                    axum::serve(listener, app)
                        .with_graceful_shutdown(async move { quit.notified().await })
                        .await
                        .map_err(|e| e.to_string())
                });
                // However the server ended, the worker stops after what is queued.
                shared.stop();
                result
            })
        };
        let worked = work_loop(explorer, &shared.status, &shared.queue);
        shared.quit.notify_one();
        shared.stop();
        let served = net
            .join()
            .map_err(|_| Error::invalid("the explorer's server thread panicked"))?;
        worked?;
        served.map_err(|e| Error::invalid(format!("the explorer's server failed: {e}")))
    }
}

fn router(shared: Shared) -> Router {
    use super::assets::{APP_JS, INDEX_HTML, STYLE_CSS};
    let asset = |ctype: &'static str, body: &'static str| {
        move || async move {
            Reply {
                code: 200,
                ctype,
                attachment: None,
                body: body.as_bytes().to_vec(),
            }
        }
    };
    Router::new()
        .route("/", get(asset("text/html; charset=utf-8", INDEX_HTML)))
        .route(
            "/index.html",
            get(asset("text/html; charset=utf-8", INDEX_HTML)),
        )
        .route(
            "/explore.js",
            get(asset("text/javascript; charset=utf-8", APP_JS)),
        )
        .route(
            "/style.css",
            get(asset("text/css; charset=utf-8", STYLE_CSS)),
        )
        .route(
            "/api/index",
            get(|State(s): State<Shared>| async move {
                Reply {
                    code: 200,
                    ctype: "application/json",
                    attachment: None,
                    body: s.index.to_vec(),
                }
            }),
        )
        .route(
            "/api/status",
            get(|State(s): State<Shared>| async move {
                let st = s.status.lock().map(|x| x.clone()).unwrap_or_default();
                Reply::json(200, &st)
            }),
        )
        .route(
            "/api/quit",
            post(|State(s): State<Shared>| async move {
                s.stop();
                s.quit.notify_one();
                Reply::json(200, &serde_json::json!({"quit": true}))
            }),
        )
        .route("/api/{what}", post(device_work))
        .fallback(|uri: axum::http::Uri| async move {
            Reply::error(404, &format!("nothing at {}", uri.path()))
        })
        .layer(axum::extract::DefaultBodyLimit::max(MAX_BODY))
        .with_state(shared)
}

/// `POST /api/model|view|save`: parsed here, queued for the device, answered when it is done.
async fn device_work(
    State(s): State<Shared>,
    UrlPath(what): UrlPath<String>,
    RawQuery(query): RawQuery,
    body: Bytes,
) -> Reply {
    let body = match std::str::from_utf8(&body) {
        Ok(b) => b,
        Err(_) => return Reply::error(400, "the request body is not UTF-8"),
    };
    let work = match parse_work(&what, body, query.as_deref().unwrap_or("")) {
        Ok(w) => w,
        Err((code, e)) => return Reply::error(code, &e),
    };
    let (tx, rx) = tokio::sync::oneshot::channel();
    {
        let (q, cv) = &*s.queue;
        match q.lock() {
            Ok(mut q) if !q.stopped => q.jobs.push_back(Job { work, reply: tx }),
            _ => return Reply::error(503, "the explorer is stopping"),
        }
        cv.notify_one();
    }
    rx.await
        .unwrap_or_else(|_| Reply::error(503, "the explorer stopped before answering"))
}

/// The work a POST asks for, or the status and one-line reason it is refused.
fn parse_work(what: &str, body: &str, query: &str) -> std::result::Result<Work, (u16, String)> {
    let bad = |e: serde_json::Error| (400, format!("malformed request: {e}"));
    match what {
        "model" => serde_json::from_str::<ModelReq>(body)
            .map(Work::Model)
            .map_err(bad),
        "view" => serde_json::from_str::<ViewReq>(body)
            .map(Work::View)
            .map_err(bad),
        "save" => {
            let format = query
                .split('&')
                .find_map(|kv| kv.strip_prefix("format="))
                .unwrap_or("npy")
                .to_string();
            if !["npy", "exr", "png"].contains(&format.as_str()) {
                return Err((400, format!("format `{format}`: npy, exr or png")));
            }
            serde_json::from_str::<ViewReq>(body)
                .map(|v| Work::Save(v, format))
                .map_err(bad)
        }
        other => Err((404, format!("no API POST /api/{other}"))),
    }
}

/// Takes the device's work until the server stops.
fn work_loop(explorer: &mut Explorer<'_>, status: &Mutex<Status>, queue: &Queue) -> Result<()> {
    let (q, cv) = &**queue;
    loop {
        let jobs: Vec<Job> = {
            let mut g = q
                .lock()
                .map_err(|_| Error::invalid("the explorer's queue was poisoned"))?;
            while g.jobs.is_empty() && !g.stopped {
                g = cv
                    .wait(g)
                    .map_err(|_| Error::invalid("the explorer's queue was poisoned"))?;
            }
            if g.jobs.is_empty() {
                return Ok(());
            }
            g.jobs.drain(..).collect()
        };
        let (keep, dropped) = coalesce(jobs.iter().map(|j| j.work.clone()).collect());
        let mut slots: Vec<Option<Job>> = jobs.into_iter().map(Some).collect();
        for &i in &dropped {
            if let Some(j) = slots[i].take() {
                let _ = j.reply.send(Reply::error(
                    409,
                    "superseded by a newer request for the same view",
                ));
            }
        }
        if let Ok(mut s) = status.lock() {
            s.superseded += dropped.len() as u64;
        }
        for i in keep {
            let Some(job) = slots[i].take() else {
                continue;
            };
            if let Ok(mut s) = status.lock() {
                s.busy = Some(describe_work(&job.work));
            }
            // A panic below would be a bug; the server answers 500 and goes on.
            let reply = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                answer(explorer, &job.work)
            }))
            .unwrap_or_else(|_| Reply::error(500, "internal error while evaluating"));
            // A page that went away no longer waits for its answer.
            let _ = job.reply.send(reply);
            if let Ok(mut s) = status.lock() {
                s.busy = None;
                s.answered += 1;
            }
        }
    }
}

fn describe_work(w: &Work) -> String {
    match w {
        Work::Model(m) => format!("reading {}", m.spec),
        Work::View(v) | Work::Save(v, _) => format!(
            "evaluating the {} view of {}",
            v.view.name(),
            v.models
                .iter()
                .map(|m| m.spec.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn answer(explorer: &mut Explorer<'_>, w: &Work) -> Reply {
    let fail = |e: Error| Reply::error(code_of(&e), &e.to_string());
    match w {
        Work::Model(m) => match explorer.describe(m) {
            Ok(v) => Reply::json(200, &v),
            Err(e) => fail(e),
        },
        Work::View(v) => match explorer.view(v) {
            Ok(r) if v.binary => Reply {
                code: 200,
                ctype: "application/octet-stream",
                attachment: None,
                body: super::api::binary_answer(r),
            },
            Ok(r) => Reply::json(200, &r),
            Err(e) => fail(e),
        },
        Work::Save(v, format) => {
            let bytes = explorer.view(v).and_then(|r| save_bytes(&r, format));
            match bytes {
                Ok(body) => Reply {
                    code: 200,
                    ctype: match format.as_str() {
                        "exr" => "image/x-exr",
                        "png" => "image/png",
                        _ => "application/octet-stream",
                    },
                    attachment: Some(format!("{}.{format}", v.view.name())),
                    body,
                },
                Err(e) => fail(e),
            }
        }
    }
}

/// A view's numbers as a file's bytes: `.npy` of every series ([`view_shape`]); EXR or PNG of
/// the first series' image (a curve has no image: EXR and PNG are refused for it).
pub fn save_bytes(resp: &ViewResp, format: &str) -> Result<Vec<u8>> {
    let dir = tempfile::tempdir()
        .map_err(|e| Error::invalid(format!("cannot make a temporary folder: {e}")))?;
    let path = dir.path().join(format!("view.{format}"));
    match format {
        "npy" => crate::io::write_npy(&path, &view_shape(resp), &view_values(resp))?,
        "exr" | "png" => {
            if !matches!(
                resp.view,
                ViewKind::Sphere | ViewKind::Rusinkiewicz | ViewKind::Slice
            ) {
                return Err(Error::invalid(format!(
                    "the {} view is a curve: save it as .npy",
                    resp.view.name()
                )));
            }
            let img = resp.values(0);
            if format == "png" && resp.view == ViewKind::Sphere {
                crate::io::png::write_png_clamped(&path, resp.width, resp.height, &img)?;
            } else if format == "png" {
                crate::io::png::write_png_log(&path, resp.width, resp.height, &img, 4.0)?;
            } else {
                crate::io::exr::Slice {
                    width: resp.width,
                    height: resp.height,
                    layers: vec![(String::new(), img)],
                    attributes: vec![
                        ("command".into(), resp.series[0].command.clone()),
                        ("variant".into(), resp.series[0].variant.clone()),
                    ],
                }
                .write(&path)?;
            }
        }
        _ => {
            return Err(Error::invalid(format!(
                "format `{format}`: npy, exr or png"
            )));
        }
    }
    std::fs::read(&path).map_err(|e| Error::io(&path, e.to_string()))
}
