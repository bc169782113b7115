//! The rows held in memory, for a caller that works on them in place (an embedding program, a
//! notebook): one table of `RowLayout` rows in run order, in the backend's precision. Given the
//! run's size ([`MemorySink::reserved`]) the table is allocated once, at its final size, and every
//! chunk is copied into it: the map is never held twice (a growing vector would reallocate,
//! holding the old and the new buffer at once), and the caller may take the vector as it is.
//! Its chunks are at most [`CHUNK_SHARE`] of the table, so a run holds little more than it.

use crate::backend::Rows;
use crate::core::row::RowLayout;
use crate::io::Dtype;
use crate::run::sink::{Chunk, Finished, Resume, Sink};
use crate::run::Error;

/// The largest chunk of a reserved table, as a fraction 1/N of its rows (at least
/// [`MIN_CHUNK_ROWS`]): a chunk is copied into the table, so it is what the run holds beside it.
pub const CHUNK_SHARE: u64 = 32;
pub const MIN_CHUNK_ROWS: u64 = 16_384;

/// Every row of a run, in order.
#[derive(Debug)]
pub struct MemorySink {
    pub layout: RowLayout,
    /// The rows (`None` until the first chunk).
    pub rows: Option<Rows>,
    /// What made them, once the run is complete.
    pub finished: Option<Finished>,
    /// The most rows a chunk may hold ([`Sink::chunk_cap`]).
    pub chunk_cap: u64,
}

impl MemorySink {
    /// Rows of `layout`.
    pub fn new(layout: RowLayout) -> MemorySink {
        MemorySink {
            layout,
            rows: None,
            finished: None,
            chunk_cap: u64::MAX,
        }
    }

    /// Rows of `layout` in `dtype`, with room for `rows` of them allocated now.
    pub fn reserved(layout: RowLayout, dtype: Dtype, rows: u64) -> MemorySink {
        let values = usize::try_from(rows).map_or(0, |r| r.saturating_mul(layout.width()));
        let table = match dtype {
            Dtype::F32 => Rows::F32(Vec::with_capacity(values)),
            Dtype::F64 => Rows::F64(Vec::with_capacity(values)),
        };
        MemorySink {
            rows: Some(table),
            chunk_cap: (rows / CHUNK_SHARE).max(MIN_CHUNK_ROWS),
            ..MemorySink::new(layout)
        }
    }
}

impl Sink for MemorySink {
    fn begin(&mut self) -> Result<Resume, Error> {
        Ok(Resume::Fresh)
    }

    fn create(&mut self) -> Result<(), Error> {
        Ok(())
    }

    fn chunk_cap(&self) -> u64 {
        self.chunk_cap
    }

    fn write(&mut self, chunk: Chunk) -> Result<(), Error> {
        match &mut self.rows {
            Some(r) => r.extend_from(chunk.rows),
            None => self.rows = Some(chunk.rows.clone()),
        }
        Ok(())
    }

    fn finish(&mut self, finished: &Finished) -> Result<(), Error> {
        self.finished = Some(finished.clone());
        Ok(())
    }

    fn stopped(&mut self) -> u64 {
        let values = self.rows.as_ref().map_or(0, Rows::len);
        self.layout.rows_in(values) as u64
    }

    fn failed(&mut self, cause: crate::backend::Error) -> Error {
        Error::Backend(cause)
    }
}
