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

/// Where a [`TraceReader`] reads into: one frame body and the record decoded from it, kept by
/// the caller so that opening the reader moves no buffer (a `Result<Self>` of the whole
/// reader would be built and then copied on the stack).
pub struct ReadBuffers {
    body: [u8; MAX_FRAME],
    record: Record,
}

impl ReadBuffers {
    /// Empty buffers.
    pub const fn new() -> Self {
        ReadBuffers {
            body: [0; MAX_FRAME],
            record: Record::End,
        }
    }
}

/// The trace being replayed, read one frame at a time into the caller's [`ReadBuffers`].
pub struct TraceReader<'b> {
    file: File,
    buf: &'b mut ReadBuffers,
}

impl<'b> TraceReader<'b> {
    /// Opens `traces.bin` and checks its magic.
    pub fn open(buf: &'b mut ReadBuffers) -> Result<Self, ReplayError> {
        let mut file = File::open(c"traces.bin")?;
        let mut magic = [0u8; MAGIC.len()];
        file.read_exact(&mut magic)?;
        if magic != MAGIC {
            return Err(ReplayError::Format);
        }
        Ok(TraceReader { file, buf })
    }

    /// The next record, decoded into the buffers' record slot (not inlined, so the decoder's
    /// temporaries stay in this call's frame).
    #[inline(never)]
    pub fn next_record(&mut self) -> Result<&Record, ReplayError> {
        let mut prefix = [0u8; LEN_BYTES];
        self.file.read_exact(&mut prefix)?;
        let n = body_len(prefix)?;
        let body = &mut self.buf.body[..n];
        self.file.read_exact(body)?;
        self.buf.record = decode(body)?;
        Ok(&self.buf.record)
    }
}

/// A host file written one frame at a time, through the caller's buffer (at least the longest
/// frame body it will write plus the length prefix).
pub struct FrameWriter<'b> {
    file: File,
    buf: &'b mut [u8],
}

impl<'b> FrameWriter<'b> {
    /// Creates (truncates) `path`.
    pub fn create(path: &core::ffi::CStr, buf: &'b mut [u8]) -> Result<Self, ReplayError> {
        Ok(FrameWriter {
            file: File::create(path)?,
            buf,
        })
    }

    /// Appends `value` as one frame (not inlined: the serializer's frame is its own).
    #[inline(never)]
    pub fn write<T: serde::Serialize>(&mut self, value: &T) -> Result<(), ReplayError> {
        let bytes = frame(value, self.buf)?;
        self.file.write_all(bytes)?;
        Ok(())
    }
}
