//! What every wire code shares, with or without the bus: the protocol's version and the error
//! of a code it does not define.

/// Version of the message layouts; a peer of another version is refused.
pub const PROTOCOL_VERSION: u32 = 14;

/// A code a wire field does not define: refused, never read as a default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownCode {
    pub field: &'static str,
    pub code: u32,
}

impl std::fmt::Display for UnknownCode {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{} = {} is not a code of this protocol (version {PROTOCOL_VERSION})", self.field, self.code)
    }
}

impl std::error::Error for UnknownCode {}
