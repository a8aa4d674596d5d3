//! A batch's missions run on the caller's rayon pool, each line written whole as it finishes and
//! added to the tally.

use rayon::prelude::*;

use crate::missions::{Batch, MissionSpec};
use crate::results::Output;
use crate::tally::Tally;
use crate::{BatchError, DrawError};

impl Batch {
    /// Runs `todo` on the current rayon pool, writing each mission's line to `output` as it
    /// finishes and calling `progress` after each; the tally of the lines written.
    ///
    /// # Errors
    /// The first failed write ([`BatchError::Io`]) stops the run; a draw that fails
    /// ([`BatchError::Draw`], not after [`Batch::load`]).
    pub fn run(
        &self,
        todo: impl Iterator<Item = Result<MissionSpec, DrawError>> + Send,
        montecarlo: Option<usize>,
        output: &Output,
        progress: &(dyn Fn() + Sync),
    ) -> Result<Tally, BatchError> {
        // Added up as one result: the first failed write (a full disk) stops the run.
        todo.par_bridge()
            .try_fold(Tally::default, |mut tally, x| {
                let x = x.map_err(|e| self.draw_error(e))?;
                let line = crate::line::run_one(self, &x, montecarlo);
                output.write(&line)?;
                progress();
                tally.add(&line);
                Ok::<_, BatchError>(tally)
            })
            .try_reduce(Tally::default, |a, b| Ok(a.merged(b)))
    }
}
