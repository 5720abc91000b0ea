//! `formats`: the one helper per file-format job that several tfa crates share.
//!
//! - [`toml`]: parse a TOML config into a serde type; an error is one line
//!   `<file>:<line>: <table.key>: <message>` ([`toml::TomlError`]), and [`toml::line_at`] is the one
//!   byte-offset → line conversion. A config may begin with `extends = "base.toml"` and hold only
//!   what differs from its base (tables merge key by key; an error is blamed on the layer that sets
//!   the field).
//! - [`csv`]: read a CSV table through the `csv` crate, each row with its 1-based file line.
//! - [`fnv`]: FNV-1a 64 (Fowler–Noll–Vo), the checksum of nn archives and predictor datasets and
//!   the stable hash of the predictor's seed labels.
//!
//! ```
//! #[derive(serde::Deserialize)]
//! struct Fit {
//!     epochs: usize,
//! }
//! let e = formats::toml::parse::<Fit>("epochs = \"x\"\n", std::path::Path::new("fit.toml"))
//!     .err()
//!     .unwrap();
//! assert!(e.to_string().starts_with("fit.toml:1: epochs: invalid type"), "{e}");
//! assert_eq!(formats::fnv::fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod csv;
pub mod fnv;
pub mod toml;
