//! The rows held in memory, for a caller that works on them in place (an embedding program, a
//! notebook): one table of `RowLayout` rows in run order, in the backend's precision.

use crate::backend::Rows;
use crate::core::row::RowLayout;
use crate::run::sink::{Chunk, Finished, Resume, Sink};
use crate::run::Error;

/// Every row of a run, in order.
#[derive(Debug)]
pub struct MemorySink {
    pub layout: RowLayout,
    /// The rows (`None` until the first chunk).
    pub rows: Option<Rows>,
    /// What made them, once the run is complete.
    pub finished: Option<Finished>,
}

impl MemorySink {
    /// Rows of `layout`.
    pub fn new(layout: RowLayout) -> MemorySink {
        MemorySink {
            layout,
            rows: None,
            finished: None,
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

    fn write(&mut self, chunk: Chunk) -> Result<(), Error> {
        match &mut self.rows {
            Some(r) => r.extend(chunk.rows.clone()),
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
