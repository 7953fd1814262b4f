//! Live outputs of `bragg reconstruct`: the OpenIGTLink flags, mapped onto
//! [`bragg_igtl::Config`], and the end-of-stream summary.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};

use bragg_igtl::shape::{DEFAULT_SHAPE_DEVICE, DEFAULT_TIP_DEVICE};
use bragg_igtl::stream::{DEFAULT_RATE_HZ, EventSink};
use bragg_igtl::{Config, DeviceName, Devices, Publisher, Rate, Stats, Target};
use clap::Args;

use crate::diag;

/// OpenIGTLink output (to 3D Slicer's OpenIGTLinkIF, PLUS, any OpenIGTLink peer): per
/// frame a `POLYDATA` (the centreline, one line cell, a `curvature_per_mm` point
/// attribute) and a `TRANSFORM` (the tip pose), at most `--igtl-rate-hz` per second.
#[derive(Debug, Clone, Args)]
pub struct IgtlArgs {
    /// Send the shape to an OpenIGTLink server at HOST:PORT (3D Slicer's OpenIGTLinkIF
    /// server listens on 18944); reconnects whenever the server comes back.
    #[arg(long, value_name = "HOST:PORT", value_parser = parse_target, conflicts_with = "igtl_listen")]
    pub igtl: Option<String>,
    /// Serve the shape to OpenIGTLink clients at `[HOST:]PORT` (host default 127.0.0.1;
    /// 0.0.0.0 for other machines; port 0 picks a free one, printed on stderr).
    #[arg(long, value_name = "[HOST:]PORT", value_parser = parse_listen)]
    pub igtl_listen: Option<SocketAddr>,
    /// Most shapes sent per second to each OpenIGTLink peer (newer shapes replace
    /// unsent ones; none is ever queued).
    #[arg(long, value_name = "HZ", default_value_t = DEFAULT_RATE_HZ, value_parser = parse_rate)]
    pub igtl_rate_hz: f64,
    /// Device name of the centreline `POLYDATA` (1–20 printable ASCII characters).
    #[arg(long, value_name = "NAME", default_value = DEFAULT_SHAPE_DEVICE, value_parser = parse_device)]
    pub igtl_shape_name: DeviceName,
    /// Device name of the tip `TRANSFORM` (1–20 printable ASCII characters).
    #[arg(long, value_name = "NAME", default_value = DEFAULT_TIP_DEVICE, value_parser = parse_device)]
    pub igtl_tip_name: DeviceName,
    /// Leave the `curvature_per_mm` point attribute out of the `POLYDATA`.
    #[arg(long)]
    pub igtl_no_curvature: bool,
}

impl IgtlArgs {
    /// The sender's configuration, if an OpenIGTLink output was asked for.
    pub fn config(&self) -> Option<Config> {
        let target = match (&self.igtl, self.igtl_listen) {
            (Some(t), _) => Target::Connect(t.clone()),
            (None, Some(a)) => Target::Listen(a),
            (None, None) => return None,
        };
        Some(Config {
            target,
            devices: Devices {
                shape: self.igtl_shape_name.clone(),
                tip: self.igtl_tip_name.clone(),
                curvature: !self.igtl_no_curvature,
            },
            // Checked by the parser.
            rate: Rate::new(self.igtl_rate_hz).unwrap_or_default(),
        })
    }
}

fn parse_target(text: &str) -> Result<String, String> {
    match text.rsplit_once(':') {
        Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok_and(|p| p > 0) => {
            Ok(text.to_owned())
        }
        _ => Err(format!(
            "expected HOST:PORT with a port 1–65535, e.g. localhost:18944; got `{text}`"
        )),
    }
}

fn parse_listen(text: &str) -> Result<SocketAddr, String> {
    if let Ok(port) = text.parse::<u16>() {
        return Ok(SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port));
    }
    text.parse::<SocketAddr>().map_err(|_| {
        format!("expected PORT or HOST:PORT with a numeric host, e.g. 18944 or 0.0.0.0:18944; got `{text}`")
    })
}

fn parse_rate(text: &str) -> Result<f64, String> {
    let hz: f64 = text.parse().map_err(|e| format!("not a number: {e}"))?;
    Rate::new(hz).map(Rate::hz).map_err(|e| e.to_string())
}

fn parse_device(text: &str) -> Result<DeviceName, String> {
    DeviceName::new(text).map_err(|e| e.to_string())
}

/// Start the sender, printing its events on stderr.
///
/// # Errors
/// The listener cannot be bound (a message for the user).
pub fn start(config: Config) -> Result<Publisher, String> {
    let sink: EventSink = std::sync::Arc::new(|e| diag!("{e}"));
    Publisher::start(config, sink).map_err(|e| e.to_string())
}

/// One stderr line about what the sender did.
pub fn summary(stats: &Stats, rate: f64) {
    let latency = match (
        stats.latency_quantile_us(0.5),
        stats.latency_quantile_us(0.99),
    ) {
        (Some(p50), Some(p99)) => format!("; latency p50 {p50} µs, p99 {p99} µs"),
        _ => String::new(),
    };
    diag!(
        "OpenIGTLink: {} shapes reconstructed, {} sent over {} connection(s); {} display frames skipped by connected peers (at most {rate} Hz each, or a slow peer){latency}",
        stats.published,
        stats.sent,
        stats.connections,
        stats.skipped
    );
}
