//! What a SOURCE argument names.

use std::fmt;
use std::path::PathBuf;

use bragg_wire::{hyperion, sm130};

/// The interrogator families.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Protocol {
    /// Micron Optics / Luna x30 core (sm130).
    Sm130,
    /// Luna Hyperion x55.
    Hyperion,
}

impl fmt::Display for Protocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Protocol::Sm130 => "sm130",
            Protocol::Hyperion => "hyperion",
        })
    }
}

/// How an sm130 client reads acquisitions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sm130Mode {
    /// Poll `#GET_UNBUFFERED_DATA`: the latest acquisition; one acquired while the client
    /// was not polling is lost (and reported as lost frames).
    #[default]
    Unbuffered,
    /// Poll `#GET_DATA`: the instrument's buffer, oldest first, so a client that falls
    /// behind for a while catches up without losing frames.
    Buffered,
    /// `#SET_STREAMING_DATA 1`: the instrument sends every acquisition.
    Streaming,
}

impl Sm130Mode {
    /// The query value naming the mode (`?mode=…`).
    pub fn as_str(self) -> &'static str {
        match self {
            Sm130Mode::Unbuffered => "unbuffered",
            Sm130Mode::Buffered => "buffered",
            Sm130Mode::Streaming => "streaming",
        }
    }
}

/// A parsed SOURCE argument.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SourceSpec {
    /// A frames CSV file.
    File(PathBuf),
    /// Frames CSV on standard input (`-`).
    Stdin,
    /// `sm130://HOST[:PORT][?mode=unbuffered|buffered|streaming]`: polls
    /// `#GET_UNBUFFERED_DATA` (port 1852 by default), polls `#GET_DATA` (`buffered`), or
    /// reads the instrument's streamed frames (`streaming`; `?streaming=1` says the same).
    Sm130 {
        /// Host name or address.
        host: String,
        /// Command port.
        port: u16,
        /// How acquisitions are read.
        mode: Sm130Mode,
    },
    /// `hyperion://HOST[:PORT][?stream_port=N]`: identification on the command port
    /// (51971 by default), peaks from the stream port (the command port + 1 unless
    /// `stream_port` says otherwise).
    Hyperion {
        /// Host name or address.
        host: String,
        /// Command port.
        port: u16,
        /// Peak stream port.
        stream_port: u16,
    },
}

impl SourceSpec {
    /// Read a SOURCE argument: a URL with a known scheme, `-`, or a path.
    ///
    /// # Errors
    /// A URL with a bad host, port or query (the message says which).
    pub fn parse(text: &str) -> Result<SourceSpec, String> {
        if text == "-" {
            return Ok(SourceSpec::Stdin);
        }
        let (protocol, rest) = if let Some(rest) = text.strip_prefix("sm130://") {
            (Protocol::Sm130, rest)
        } else if let Some(rest) = text.strip_prefix("hyperion://") {
            (Protocol::Hyperion, rest)
        } else if text.contains("://") {
            return Err(format!(
                "`{text}`: unknown scheme; the interrogator sources are sm130://HOST[:PORT] and hyperion://HOST[:PORT]"
            ));
        } else {
            return Ok(SourceSpec::File(PathBuf::from(text)));
        };
        let (authority, query) = rest.split_once('?').unwrap_or((rest, ""));
        let authority = authority.trim_end_matches('/');
        let (host, port) = split_host_port(authority).map_err(|e| format!("`{text}`: {e}"))?;
        let default_port = match protocol {
            Protocol::Sm130 => sm130::DEFAULT_PORT,
            Protocol::Hyperion => hyperion::COMMAND_PORT,
        };
        let port = port.unwrap_or(default_port);
        let mut mode: Option<Sm130Mode> = None;
        let mut stream_port = None;
        for pair in query.split('&').filter(|p| !p.is_empty()) {
            let (key, value) = pair.split_once('=').unwrap_or((pair, ""));
            let chosen = match (protocol, key) {
                (Protocol::Sm130, "streaming") => match value {
                    "1" | "true" => Some(Sm130Mode::Streaming),
                    "0" | "false" => Some(Sm130Mode::Unbuffered),
                    _ => {
                        return Err(format!("`{text}`: streaming takes 0 or 1, not `{value}`"));
                    }
                },
                (Protocol::Sm130, "mode") => match value {
                    "unbuffered" => Some(Sm130Mode::Unbuffered),
                    "buffered" => Some(Sm130Mode::Buffered),
                    "streaming" => Some(Sm130Mode::Streaming),
                    _ => {
                        return Err(format!(
                            "`{text}`: mode is unbuffered, buffered or streaming, not `{value}`"
                        ));
                    }
                },
                _ => None,
            };
            if let Some(m) = chosen {
                if mode.is_some_and(|old| old != m) {
                    return Err(format!(
                        "`{text}`: two modes ({} and {}); give one",
                        mode.map_or("", Sm130Mode::as_str),
                        m.as_str()
                    ));
                }
                mode = Some(m);
                continue;
            }
            match (protocol, key) {
                (Protocol::Hyperion, "stream_port") => {
                    stream_port = Some(parse_port(value).map_err(|e| format!("`{text}`: {e}"))?);
                }
                _ => {
                    let known = match protocol {
                        Protocol::Sm130 => "mode, streaming",
                        Protocol::Hyperion => "stream_port",
                    };
                    return Err(format!(
                        "`{text}`: unknown option `{key}` for {protocol} (known: {known})"
                    ));
                }
            }
        }
        Ok(match protocol {
            Protocol::Sm130 => SourceSpec::Sm130 {
                host,
                port,
                mode: mode.unwrap_or_default(),
            },
            Protocol::Hyperion => SourceSpec::Hyperion {
                host,
                port,
                stream_port: match stream_port {
                    Some(p) => p,
                    None => port.checked_add(1).ok_or_else(|| {
                        format!("`{text}`: port {port} has no next port for the peak stream; give ?stream_port=N")
                    })?,
                },
            },
        })
    }

    /// Is this an interrogator (not a file or stdin)?
    pub fn is_live(&self) -> bool {
        matches!(self, SourceSpec::Sm130 { .. } | SourceSpec::Hyperion { .. })
    }
}

impl fmt::Display for SourceSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SourceSpec::File(p) => write!(f, "{}", p.display()),
            SourceSpec::Stdin => f.write_str("<stdin>"),
            SourceSpec::Sm130 { host, port, mode } => {
                write!(f, "sm130://{}:{port}", bracket(host))?;
                if *mode != Sm130Mode::Unbuffered {
                    write!(f, "?mode={}", mode.as_str())?;
                }
                Ok(())
            }
            SourceSpec::Hyperion {
                host,
                port,
                stream_port,
            } => write!(
                f,
                "hyperion://{}:{port}?stream_port={stream_port}",
                bracket(host)
            ),
        }
    }
}

fn bracket(host: &str) -> String {
    if host.contains(':') {
        format!("[{host}]")
    } else {
        host.to_owned()
    }
}

fn parse_port(text: &str) -> Result<u16, String> {
    text.parse::<u16>()
        .map_err(|_| format!("`{text}` is not a port number (0 to 65535)"))
}

fn split_host_port(authority: &str) -> Result<(String, Option<u16>), String> {
    if authority.is_empty() {
        return Err("no host".to_owned());
    }
    if let Some(rest) = authority.strip_prefix('[') {
        let (host, after) = rest
            .split_once(']')
            .ok_or_else(|| "an IPv6 address needs its closing `]`".to_owned())?;
        let port = match after {
            "" => None,
            p => Some(parse_port(p.strip_prefix(':').ok_or_else(|| {
                format!("`{p}` after the address is not `:PORT`")
            })?)?),
        };
        return Ok((host.to_owned(), port));
    }
    match authority.rsplit_once(':') {
        Some((host, port)) if !host.contains(':') => {
            if host.is_empty() {
                return Err("no host".to_owned());
            }
            Ok((host.to_owned(), Some(parse_port(port)?)))
        }
        Some(_) => Err("an IPv6 address goes in brackets: [::1]:PORT".to_owned()),
        None => Ok((authority.to_owned(), None)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_and_their_defaults() {
        assert_eq!(
            SourceSpec::parse("sm130://10.0.0.5").unwrap_or(SourceSpec::Stdin),
            SourceSpec::Sm130 {
                host: "10.0.0.5".into(),
                port: 1852,
                mode: Sm130Mode::Unbuffered
            }
        );
        assert_eq!(
            SourceSpec::parse("hyperion://lab:6000").unwrap_or(SourceSpec::Stdin),
            SourceSpec::Hyperion {
                host: "lab".into(),
                port: 6000,
                stream_port: 6001
            }
        );
        assert_eq!(
            SourceSpec::parse("hyperion://[::1]?stream_port=9").unwrap_or(SourceSpec::Stdin),
            SourceSpec::Hyperion {
                host: "::1".into(),
                port: 51971,
                stream_port: 9
            }
        );
        assert_eq!(
            SourceSpec::parse("sm130://h:1?streaming=1").unwrap_or(SourceSpec::Stdin),
            SourceSpec::Sm130 {
                host: "h".into(),
                port: 1,
                mode: Sm130Mode::Streaming
            }
        );
        for (url, mode) in [
            ("sm130://h?mode=buffered", Sm130Mode::Buffered),
            ("sm130://h?mode=streaming&streaming=1", Sm130Mode::Streaming),
            ("sm130://h?mode=unbuffered", Sm130Mode::Unbuffered),
        ] {
            let spec = SourceSpec::parse(url).unwrap_or(SourceSpec::Stdin);
            assert_eq!(
                spec,
                SourceSpec::Sm130 {
                    host: "h".into(),
                    port: 1852,
                    mode
                },
                "{url}"
            );
            // Displayed as it parses back.
            assert_eq!(SourceSpec::parse(&spec.to_string()), Ok(spec.clone()));
        }
        assert_eq!(SourceSpec::parse("-"), Ok(SourceSpec::Stdin));
        assert_eq!(
            SourceSpec::parse("frames.csv"),
            Ok(SourceSpec::File("frames.csv".into()))
        );
        for bad in [
            "sm130://",
            "sm130://h:99999",
            "hyperion://h?port=3",
            "ftp://x",
            "sm130://h?streaming=maybe",
            "sm130://h?mode=fast",
            "sm130://h?mode=buffered&streaming=1",
            "hyperion://h:65535",
        ] {
            assert!(SourceSpec::parse(bad).is_err(), "{bad}");
        }
    }
}
