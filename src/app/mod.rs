//! The application: the command line ([`cli`], with its progress bar [`progress`], its stop
//! signals [`signals`] and `auto`'s remembered adapters [`adapter_cache`]), figures ([`plot`]), benchmarks ([`bench`]) and the papers reproduced
//! ([`reproduce`]).

pub mod adapter_cache;
pub mod bench;
pub mod cli;
pub mod plot;
pub mod progress;
pub mod reproduce;
pub mod signals;

/// The command line reports an error as its message (`error: …` on stderr, exit status 1), so
/// every layer's error becomes its text where a command meets it with `?`.
macro_rules! message {
    ($($t:ty),* $(,)?) => {
        $(impl From<$t> for String {
            fn from(e: $t) -> String {
                e.to_string()
            }
        })*
    };
}

message!(
    crate::io::Error,
    crate::table::Error,
    crate::export::Error,
    crate::fit::Error,
    crate::reduce::Error,
    crate::backend::Error,
    crate::run::Error,
    crate::plan::Error,
    crate::Error,
    crate::spec::SpecError,
    crate::core::wing::WingError,
);
