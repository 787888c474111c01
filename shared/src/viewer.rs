//! The `--viewer web[=PORT]` sink's ports and address, for the monitor that serves it and the
//! launcher that prints it: Rerun's web viewer on localhost:PORT, the stream it reads on PORT+1.

/// The web viewer's port when `--viewer web` names none.
pub const DEFAULT_WEB_PORT: u16 = 9090;

/// The web viewer's port of a `--viewer` value: `Ok(None)` when it is not `web[=PORT]`.
pub fn web_port(value: &str) -> Result<Option<u16>, String> {
    match value.split_once('=') {
        None if value == "web" => Ok(Some(DEFAULT_WEB_PORT)),
        Some(("web", p)) => match p.parse::<u16>() {
            Ok(port) if (1024..u16::MAX).contains(&port) => Ok(Some(port)),
            _ => Err(format!("--viewer web={p}: a port from 1024 to 65534 (the stream takes the next one)")),
        },
        _ => Ok(None),
    }
}

/// A `--viewer` value, read once for the launcher (which checks them before anything is made)
/// and the monitor (which opens them).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SinkSpec {
    /// `save` (the run folder's `recording.rrd`) or `save=FILE`.
    Save(Option<std::path::PathBuf>),
    /// A viewer started from PATH.
    Spawn,
    /// A running viewer: `connect` (the default address) or `connect=URL`.
    Connect(Option<String>),
    /// Rerun's web viewer served on localhost: `web` or `web=PORT`.
    Web(u16),
}

/// The `--viewer` values (each may list several, comma-separated) as sinks; `none` alone means
/// none. A value of no sink's form, a bad port, or `none` beside a sink is refused with the forms.
pub fn parse_sinks(values: &[String]) -> Result<Vec<SinkSpec>, String> {
    let mut v = Vec::new();
    let mut none = false;
    for s in values.iter().flat_map(|s| s.split(',')) {
        let (kind, arg) = s.split_once('=').map_or((s, None), |(k, a)| (k, Some(a)));
        v.push(match (kind, arg) {
            ("none", None) => {
                none = true;
                continue;
            }
            ("save", None) => SinkSpec::Save(None),
            ("save", Some(p)) if !p.is_empty() => SinkSpec::Save(Some(p.into())),
            ("spawn", None) => SinkSpec::Spawn,
            ("connect", None) => SinkSpec::Connect(None),
            ("connect", Some(url)) if !url.is_empty() => SinkSpec::Connect(Some(url.to_owned())),
            ("web", _) => SinkSpec::Web(web_port(s)?.expect("a web value")),
            _ => return Err(format!("--viewer {s}: expected save[=FILE], spawn, connect[=URL], web[=PORT] or none")),
        });
    }
    if none && !v.is_empty() {
        return Err("--viewer none cannot be combined with other sinks".into());
    }
    // One sink named twice is one sink (`save=y.rrd` twice would otherwise claim the file twice
    // and refuse its own claim).
    let mut unique: Vec<SinkSpec> = Vec::with_capacity(v.len());
    for spec in v {
        if !unique.contains(&spec) {
            unique.push(spec);
        }
    }
    // Each web viewer serves on its port and streams on the next: two whose ports meet would
    // race for one of them.
    let ports: Vec<u16> = unique.iter().filter_map(|s| if let SinkSpec::Web(p) = s { Some(*p) } else { None }).collect();
    for (i, a) in ports.iter().enumerate() {
        if let Some(b) = ports[i + 1..].iter().find(|b| a.abs_diff(**b) <= 1) {
            return Err(format!("--viewer web={a} and web={b}: each web viewer takes its port and the next (its stream's); give ports at least 2 apart"));
        }
    }
    Ok(unique)
}

/// Whether something accepts connections at `host` (`127.0.0.1:9876`), looked at for 300 ms.
pub fn listening(host: &str) -> bool {
    use std::net::ToSocketAddrs;
    host.to_socket_addrs().ok().into_iter().flatten().any(|a| std::net::TcpStream::connect_timeout(&a, std::time::Duration::from_millis(300)).is_ok())
}

/// Refuses a web viewer's `port` (or its stream's, the next) that something already listens
/// on; `what` names the option in the message (`--viewer web=9090`, `--port 9090`).
pub fn check_web_ports_free(port: u16, what: &str) -> Result<(), String> {
    if port == u16::MAX {
        return Err(format!("{what}: the web viewer uses {port} and the next port, and there is none after {port}; choose another port"));
    }
    for p in [port, port + 1] {
        if listening(&format!("127.0.0.1:{p}")) {
            return Err(format!("{what}: port {p} is taken (the web viewer uses {port} and its stream {}); choose another port", port + 1));
        }
    }
    Ok(())
}

/// The address of a Rerun gRPC proxy (a viewer's, or the web sink's stream) on this machine.
pub fn local_url(port: u16) -> String {
    format!("rerun+http://127.0.0.1:{port}/proxy")
}

/// The stream's proxy address for the web viewer on `port`.
pub fn web_stream_url(port: u16) -> String {
    local_url(port + 1)
}

/// The address a browser opens: the viewer, told where the stream is (URL-encoded).
pub fn web_url(port: u16) -> String {
    let stream = web_stream_url(port).replace(':', "%3A").replace('/', "%2F").replace('+', "%2B");
    format!("http://127.0.0.1:{port}/?url={stream}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn web_values_give_their_port_and_a_bad_port_is_refused_with_the_range() {
        assert_eq!(web_port("web"), Ok(Some(9090)));
        assert_eq!(web_port("web=8123"), Ok(Some(8123)));
        assert_eq!(web_port("save"), Ok(None));
        assert!(web_port("web=80").unwrap_err().contains("1024 to 65534"));
        assert_eq!(web_url(9090), "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9091%2Fproxy");
    }

    #[test]
    fn viewer_values_read_as_sinks_and_a_bad_one_is_refused_with_the_forms() {
        let v = |s: &[&str]| parse_sinks(&s.iter().map(|x| x.to_string()).collect::<Vec<_>>());
        assert_eq!(v(&["save,spawn", "web=9200"]), Ok(vec![SinkSpec::Save(None), SinkSpec::Spawn, SinkSpec::Web(9200)]));
        assert_eq!(v(&["none"]), Ok(vec![]));
        for bad in [&["web=1"][..], &["sav"], &["save="], &["none", "save"], &["connect="]] {
            assert!(v(bad).is_err(), "{bad:?}");
        }
        // Was (the twentieth hostile session): web=19500 and web=19501 raced for port 19501.
        assert!(v(&["web=19500", "web=19501"]).unwrap_err().contains("at least 2 apart"));
        assert_eq!(v(&["web=19500", "web=19500"]), Ok(vec![SinkSpec::Web(19500)]));
        assert_eq!(v(&["web=19500", "web=19502"]), Ok(vec![SinkSpec::Web(19500), SinkSpec::Web(19502)]));
    }
}
