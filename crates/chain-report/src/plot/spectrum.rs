//! `spectrum`: spectra against the frequency in Hz (Fig. 10: spectrum
//! tables, the DCT of v² of one grain); `--y-col power` draws X_k².

use chain_io::tables::spectrum;

use crate::draw::xy::Mark;
use crate::plot::Scale;
use crate::plot::lines::LineKind;

/// DCT spectra of the spectrum tables.
#[derive(Debug, Clone, Copy, Default)]
pub struct Spectrum;

impl LineKind for Spectrum {
    const NAME: &'static str = "spectrum";
    const COLUMNS: (&'static str, &'static str) =
        (spectrum::col::frequency_hz, spectrum::col::dct_mm2_per_us2);
    const SCALES: (Scale, Scale) = (Scale::Lin, Scale::Lin);
    const MARK: Mark = Mark::Line;
    const THIN: bool = true;
}
