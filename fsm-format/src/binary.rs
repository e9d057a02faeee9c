//! The binary controller file (`.gfsm`): a fixed header, a postcard body and a CRC-32.
//!
//! ```text
//! offset  size  field
//! 0       4     magic "GFSM"
//! 4       2     format version, little-endian (this build writes 1 and 2, and reads both)
//! 6       1     kind: 0 = PFSM, 1 = network
//! 7       1     method code (Method::code)
//! 8       4     body length n, little-endian
//! 12      n     body: postcard encoding of `Body`
//! 12+n    4     CRC-32 (IEEE) of bytes 0..12+n, little-endian
//! ```
//! The versions have one layout. Version 2 says that a network's ground inputs read the filtered
//! floor ([`FloorInputs::Filtered`], docs/semantics.md E2); a network of version 1 reads each
//! sensor's own level ([`FloorInputs::EachSensor`]), as the builds before a1e2b42 designed them
//! (the builds from a1e2b42 to 075f1e1 designed with the filtered floor and still wrote version
//! 1: docs/formats.md says how to mark such a file). A PFSM is written as version 1, which
//! earlier builds read; a network as version 2, which they refuse rather than run it with other
//! inputs than it was designed with. No build writes a PFSM of version 2, and none is read.
//!
//! Decoding checks, in order: the magic, the minimum length, the version, the declared length
//! (no bytes missing, none after), the checksum, the method and the kind, the body, and finally
//! that the controller is valid for its method.

use crate::controller::{Body, Controller, FloorInputs};
use crate::method::{Architecture, Method};
use crate::validate::Invalid;

/// First bytes of every controller file.
pub const MAGIC: [u8; 4] = *b"GFSM";

/// The newest format version this build writes; it reads this one and every older one.
pub const FORMAT_VERSION: u16 = 2;

/// The format version `controller` is written as: the oldest that says what it is (see the
/// module's documentation).
pub fn version_of(controller: &Controller) -> u16 {
    match &controller.body {
        Body::Network(network) if network.floor == FloorInputs::Filtered => 2,
        _ => 1,
    }
}

/// The bytes 68 65 6c 6c (`hell`): in hex, and as text where they are printable ASCII.
fn first_bytes(bytes: &[u8]) -> String {
    if bytes.is_empty() {
        return "nothing".into();
    }
    let hex: Vec<String> = bytes.iter().map(|b| format!("{b:02x}")).collect();
    let noun = if bytes.len() == 1 { "byte" } else { "bytes" };
    if bytes.iter().all(|b| b.is_ascii_graphic() || *b == b' ') {
        format!("the {noun} {} (`{}`)", hex.join(" "), String::from_utf8_lossy(bytes))
    } else {
        format!("the {noun} {}", hex.join(" "))
    }
}

const HEADER_LEN: usize = 12;
const TRAILER_LEN: usize = 4;

/// Why bytes are not a controller file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BinaryError {
    /// Fewer bytes than the header and trailer, or than the header's body length says.
    #[error("truncated controller file: {len} bytes, expected {expected}")]
    Truncated {
        /// Bytes present.
        len: usize,
        /// Bytes needed.
        expected: usize,
    },
    /// The file does not start with the magic bytes.
    #[error("not a gianduja controller file (it starts with {}, where one starts with `GFSM`)", first_bytes(found))]
    NotAController {
        /// The first bytes found.
        found: Vec<u8>,
    },
    /// Written by a newer gianduja.
    #[error(
        "controller file format version {found} is newer than this build reads (version {FORMAT_VERSION}); update gianduja"
    )]
    FutureVersion {
        /// The version in the file.
        found: u16,
    },
    /// Version 0 never existed.
    #[error("controller file format version 0 is not a valid version")]
    BadVersion,
    /// Bytes after the trailer.
    #[error("controller file has {0} unexpected {noun} after its checksum", noun = if *.0 == 1 { "byte" } else { "bytes" })]
    TrailingBytes(usize),
    /// The content does not match its checksum.
    #[error("controller file is corrupt: checksum {found:08x}, content gives {computed:08x}")]
    Checksum {
        /// Stored checksum.
        found: u32,
        /// Checksum of the content.
        computed: u32,
    },
    /// A method code this build does not know.
    #[error("unknown method code {0} in controller file")]
    UnknownMethod(u8),
    /// A kind byte that is neither PFSM nor network.
    #[error("unknown controller kind {0} in controller file (0 = PFSM, 1 = network)")]
    UnknownKind(u8),
    /// Header kind and method disagree, or header and body.
    #[error("controller file header says {header}, but {found}")]
    Mismatch {
        /// What the header says.
        header: String,
        /// What was found.
        found: String,
    },
    /// The body does not decode.
    #[error("controller file body does not decode: {0}")]
    Body(String),
    /// The controller decodes but its method does not allow it.
    #[error("{0}")]
    Invalid(Invalid),
}

// Not `#[from]`: that would make the message also the error's source, and chains printed with
// `{:#}` would say it twice.
impl From<Invalid> for BinaryError {
    fn from(e: Invalid) -> Self {
        BinaryError::Invalid(e)
    }
}

fn kind_code(a: Architecture) -> u8 {
    match a {
        Architecture::Pfsm => 0,
        Architecture::Network => 1,
    }
}

/// Encodes `controller` as a binary controller file. The controller should be valid
/// ([`Controller::validate`]); decoding refuses invalid ones.
pub fn encode(controller: &Controller) -> Vec<u8> {
    let body = postcard::to_allocvec(&controller.body).expect("postcard encodes every Body into a Vec");
    let mut out = Vec::with_capacity(HEADER_LEN + body.len() + TRAILER_LEN);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&version_of(controller).to_le_bytes());
    out.push(kind_code(controller.architecture()));
    out.push(controller.method.code());
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(&body);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Decodes and validates a binary controller file.
pub fn decode(bytes: &[u8]) -> Result<Controller, BinaryError> {
    let minimum = HEADER_LEN + TRAILER_LEN;
    if bytes.len() >= MAGIC.len() && bytes[..MAGIC.len()] != MAGIC {
        return Err(BinaryError::NotAController { found: bytes[..MAGIC.len()].to_vec() });
    }
    if bytes.len() < minimum {
        if bytes.len() < MAGIC.len() && !MAGIC.starts_with(bytes) {
            return Err(BinaryError::NotAController { found: bytes.to_vec() });
        }
        return Err(BinaryError::Truncated { len: bytes.len(), expected: minimum });
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version == 0 {
        return Err(BinaryError::BadVersion);
    }
    if version > FORMAT_VERSION {
        return Err(BinaryError::FutureVersion { found: version });
    }
    let body_len = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes")) as usize;
    let expected = HEADER_LEN.saturating_add(body_len).saturating_add(TRAILER_LEN);
    if bytes.len() < expected {
        return Err(BinaryError::Truncated { len: bytes.len(), expected });
    }
    if bytes.len() > expected {
        return Err(BinaryError::TrailingBytes(bytes.len() - expected));
    }
    let content = &bytes[..HEADER_LEN + body_len];
    let found = u32::from_le_bytes(bytes[HEADER_LEN + body_len..].try_into().expect("4 bytes"));
    let computed = crc32fast::hash(content);
    if found != computed {
        return Err(BinaryError::Checksum { found, computed });
    }
    let method = Method::from_code(bytes[7]).ok_or(BinaryError::UnknownMethod(bytes[7]))?;
    let kind = bytes[6];
    if kind > 1 {
        return Err(BinaryError::UnknownKind(kind));
    }
    if kind != kind_code(method.architecture()) {
        return Err(BinaryError::Mismatch {
            header: format!("method {method}"),
            found: format!("kind {kind} ({})", if kind == 0 { "PFSM" } else { "network" }),
        });
    }
    // The checksum is right, so the file is intact: a body that does not decode was laid out by
    // another program or build than this one, under the same version number.
    let foreign = |what: String| {
        BinaryError::Body(format!(
            "{what} (the {body_len}-byte body has a correct checksum, so the file is intact, but it is \
             not this build's layout of format version {version}: write it again from its .toml or \
             AutoMoDe string with this gianduja)"
        ))
    };
    let (body, rest): (Body, &[u8]) = postcard::take_from_bytes(&bytes[HEADER_LEN..HEADER_LEN + body_len])
        .map_err(|e| foreign(postcard_problem(&e).to_string()))?;
    if !rest.is_empty() {
        let bytes = if rest.len() == 1 { "byte" } else { "bytes" };
        return Err(foreign(format!("{} {bytes} left after the controller", rest.len())));
    }
    let mut controller = Controller { method, body };
    match (&mut controller.body, version) {
        (Body::Network(network), 1) => network.floor = FloorInputs::EachSensor,
        (Body::Pfsm(_), 2..) => {
            return Err(foreign(format!("a PFSM of format version {version}, which only networks have")));
        }
        _ => {}
    }
    if kind_code(controller.architecture()) != kind {
        return Err(BinaryError::Mismatch {
            header: format!("kind {kind}"),
            found: "the body is of the other kind".to_string(),
        });
    }
    controller.validate()?;
    Ok(controller)
}

/// What went wrong decoding postcard bytes, in words (postcard's own texts name its internals:
/// "Serde Deserialization Error", "varint").
pub fn postcard_problem(error: &postcard::Error) -> &'static str {
    use postcard::Error as E;
    match error {
        E::DeserializeUnexpectedEnd => "the data ends before its last field",
        E::DeserializeBadVarint => "a number's encoding runs past its largest length",
        E::DeserializeBadBool => "a yes/no field holds neither 0 nor 1",
        E::DeserializeBadChar | E::DeserializeBadUtf8 => "a text field is not UTF-8",
        E::DeserializeBadOption => "an optional field's marker is neither 0 nor 1",
        E::DeserializeBadEnum => "a field's kind number is beyond any kind",
        E::SerdeDeCustom => "a field holds a value or kind number this build does not know",
        _ => "the data is not in the layout this build reads",
    }
}

/// The CRC-32 that identifies a controller's encoding (the file's trailer): what `verify` prints
/// and what the robot's status file reports.
pub fn checksum(controller: &Controller) -> u32 {
    let bytes = encode(controller);
    u32::from_le_bytes(bytes[bytes.len() - TRAILER_LEN..].try_into().expect("4 bytes"))
}
