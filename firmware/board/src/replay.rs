//! The PIL's host files over semihosting: the trace in, the results and report out.
//!
//! Paths are relative to QEMU's working directory (`board/qemu-run` runs it in the PIL
//! directory).

use pil_trace::{body_len, decode, frame, Record, LEN_BYTES, MAGIC, MAX_FRAME};
use semihosting::fs::File;
use semihosting::io::{Read, Write};

/// Why the replay stopped early.
#[derive(Clone, Copy, Debug, PartialEq, Eq, defmt::Format)]
pub enum ReplayError {
    /// A host file could not be opened, read or written.
    Io,
    /// The trace is not in the format `pil-trace` describes.
    Format,
}

impl From<semihosting::io::Error> for ReplayError {
    fn from(_: semihosting::io::Error) -> Self {
        ReplayError::Io
    }
}

impl From<pil_trace::Error> for ReplayError {
    fn from(_: pil_trace::Error) -> Self {
        ReplayError::Format
    }
}

/// The trace being replayed, read one frame at a time (RAM: one frame buffer).
pub struct TraceReader {
    file: File,
    body: [u8; MAX_FRAME],
}

impl TraceReader {
    /// Opens `traces.bin` and checks its magic.
    pub fn open() -> Result<Self, ReplayError> {
        let mut file = File::open(c"traces.bin")?;
        let mut magic = [0u8; MAGIC.len()];
        file.read_exact(&mut magic)?;
        if magic != MAGIC {
            return Err(ReplayError::Format);
        }
        Ok(TraceReader {
            file,
            body: [0; MAX_FRAME],
        })
    }

    /// The next record.
    pub fn next_record(&mut self) -> Result<Record, ReplayError> {
        let mut prefix = [0u8; LEN_BYTES];
        self.file.read_exact(&mut prefix)?;
        let n = body_len(prefix)?;
        let body = &mut self.body[..n];
        self.file.read_exact(body)?;
        Ok(decode(body)?)
    }
}

/// A host file written one frame at a time.
pub struct FrameWriter {
    file: File,
    buf: [u8; LEN_BYTES + MAX_FRAME],
}

impl FrameWriter {
    /// Creates (truncates) `path`.
    pub fn create(path: &core::ffi::CStr) -> Result<Self, ReplayError> {
        Ok(FrameWriter {
            file: File::create(path)?,
            buf: [0; LEN_BYTES + MAX_FRAME],
        })
    }

    /// Appends `value` as one frame.
    pub fn write<T: serde::Serialize>(&mut self, value: &T) -> Result<(), ReplayError> {
        let bytes = frame(value, &mut self.buf)?;
        self.file.write_all(bytes)?;
        Ok(())
    }
}
