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
}
