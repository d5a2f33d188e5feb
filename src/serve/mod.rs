//! `vkbrdf explore`: BRDF Explorer's views (polar plot, (θh, θd) image, (θo, φ) image, lit
//! sphere, albedo) evaluated on the device and served to a page in the browser; and
//! `vkbrdf report`'s page of the checks.
//!
//! [`api`] holds the views as requests and answers, with no HTTP: a test drives it directly, and
//! `explore --dump` writes the same numbers without a server. [`http`] serves the embedded page
//! and the API with tiny_http on one worker (the device is one), dropping a request a newer one
//! from the same page and view has superseded. [`report`] assembles the commands' JSON into one
//! page. Nothing here prints or reads the environment: the CLI hands over its options.

pub mod api;
pub mod http;
pub mod report;

/// The page and its script and style, embedded in the binary: the page loads nothing else.
pub mod assets {
    /// The page.
    pub const INDEX_HTML: &str = include_str!("../../assets/explore.html");
    /// Its script.
    pub const APP_JS: &str = include_str!("../../assets/explore.js");
    /// Its style, shared with the report.
    pub const STYLE_CSS: &str = include_str!("../../assets/style.css");
}
