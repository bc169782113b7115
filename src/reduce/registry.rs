//! The registry's macro, [`reductions!`]: from the list of kinds in `mod.rs` (each
//! `module::Type { first: T, key: T, … }`, its request keys with the types that hold them, the
//! first naming the kind) it makes everything that names the kinds one by one, so that nothing
//! else does: the [`Request`](super::Request) (a field per key), the
//! [`Reducer`](super::Reducer) and the [`State`](super::State) (a field per kind, by its first
//! key), [`KINDS`](super::KINDS), and the loops that take each row, merge, save, load and write
//! through the kinds in their order.

/// See the module.
macro_rules! reductions {
    ($( $module:ident :: $kind:ident {
        $first:ident : $fty:ty $(, $key:ident : $kty:ty)* $(,)?
    } ),* $(,)?) => {
        /// What a sweep is asked to reduce to: a field per key of [`KINDS`] (`None` or `false`:
        /// not given), the `[output]` keys of the spec and the flags of `sweep`. As a record,
        /// what `reductions.json` writes under `request`.
        #[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct Request {
            $( pub $first: $fty, $( pub $key: $kty, )* )*
        }

        impl Request {
            /// True when a reduction is asked for: the first key of a kind is given.
            pub fn any(&self) -> bool {
                false $( || Field::value(&self.$first).is_some() )*
            }

            /// The value given for `key` (`None`: not given, or no such key).
            pub fn get(&self, key: &str) -> Option<Value> {
                match key {
                    $(
                        stringify!($first) => Field::value(&self.$first),
                        $( stringify!($key) => Field::value(&self.$key), )*
                    )*
                    _ => None,
                }
            }

            /// Gives `key` the value `v`; false, and nothing changes, when there is no such key
            /// or it takes another kind of value.
            pub fn set(&mut self, key: &str, v: Value) -> bool {
                match key {
                    $(
                        stringify!($first) => Field::set(&mut self.$first, v),
                        $( stringify!($key) => Field::set(&mut self.$key, v), )*
                    )*
                    _ => false,
                }
            }

            /// This request over `under`: each key given here, the others as `under` gives
            /// them (the flags over the spec's `[output]` table).
            pub fn over(&self, under: Request) -> Request {
                Request {
                    $(
                        $first: Field::or(&self.$first, under.$first),
                        $( $key: Field::or(&self.$key, under.$key), )*
                    )*
                }
            }
        }

        /// The kinds of reduction, in the order they take each row.
        pub const KINDS: &[Kind] = &[ $( Kind::of::<$module::$kind>(), )* ];

        /// The reductions of one sweep, compiled, and their state: a field per kind of [`KINDS`]
        /// (`None`: not asked for).
        #[derive(Clone, Debug)]
        pub struct Reducer {
            pub columns: Columns,
            pub request: Request,
            /// Rows seen, and of them invalid.
            pub rows: u64,
            pub invalid: u64,
            /// The rows are f32 values (written as such).
            pub single: bool,
            $( pub $first: Option<$module::$kind>, )*
            /// `index` then the row being taken.
            ext: Vec<f64>,
        }

        /// The saved reductions of some of a sweep's combinations (the module `state`).
        #[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
        pub struct State {
            /// The request, as `reductions.json` records it ([`Request::describe`]).
            pub request: serde_json::Value,
            /// The columns the expressions were compiled over ([`Columns`]).
            pub columns: Vec<String>,
            pub rows: u64,
            pub invalid: u64,
            /// The rows are f32 values.
            pub single: bool,
            $( pub $first: Option<<$module::$kind as Reduction>::State>, )*
        }

        impl Reducer {
            /// Compiles a request for `spec`'s rows: each kind asked for checks its keys and
            /// compiles its expressions here, before any row.
            pub fn new(spec: &Spec, request: &Request) -> Result<Reducer, Error> {
                let columns = Columns::of(spec);
                let cx = Context { spec, columns: &columns };
                $( let $first = <$module::$kind as Reduction>::new(request, &cx)?; )*
                Ok(Reducer {
                    ext: vec![0.0; columns.names.len()],
                    columns,
                    request: request.clone(),
                    rows: 0,
                    invalid: 0,
                    single: false,
                    $( $first, )*
                })
            }

            /// One valid row through the kinds: those that see every valid row, then the
            /// others in order until one holds it back.
            fn take(&mut self, row: &Row<'_>) {
                $(
                    if let (Sees::AllValid, Some(k)) =
                        (<$module::$kind as Reduction>::SEES, &mut self.$first)
                    {
                        k.take(row);
                    }
                )*
                $(
                    if let (Sees::Passed, Some(k)) =
                        (<$module::$kind as Reduction>::SEES, &mut self.$first)
                    {
                        if !k.take(row) {
                            return;
                        }
                    }
                )*
            }

            fn end_chunk(&mut self, chunk: &Chunk<'_>) {
                $( if let Some(k) = &mut self.$first { k.end_chunk(chunk); } )*
            }

            fn merge_kinds(&mut self, o: Reducer) {
                $( if let (Some(a), Some(b)) = (&mut self.$first, o.$first) { a.merge(b); } )*
            }

            /// The state of the reductions so far.
            pub fn state(&self) -> State {
                State {
                    request: self.request.describe(),
                    columns: self.columns.names.clone(),
                    rows: self.rows,
                    invalid: self.invalid,
                    single: self.single,
                    $( $first: self.$first.as_ref().map(Reduction::state), )*
                }
            }

            /// Loads the kinds' saved states (each kind's only where it is asked for).
            fn load(&mut self, state: State) -> Result<(), Error> {
                $(
                    match (&mut self.$first, state.$first) {
                        (Some(k), Some(s)) => k.load(s, &self.columns)?,
                        (None, None) => {}
                        _ => return Err(Error::BadState(<$module::$kind as Reduction>::UNLIKE)),
                    }
                )*
                self.rows = state.rows;
                self.invalid = state.invalid;
                self.single = state.single;
                Ok(())
            }

            fn write_kinds(&self, folder: &Folder<'_>) -> Result<Vec<PathBuf>, Error> {
                let mut files = Vec::new();
                $( if let Some(k) = &self.$first { files.extend(k.write(folder)?); } )*
                Ok(files)
            }

            fn counts(&self) -> Vec<(&'static str, serde_json::Value)> {
                let mut counts = Vec::new();
                $( counts.extend(<$module::$kind as Reduction>::counts(self.$first.as_ref())); )*
                counts
            }

            /// What the kinds say of their results when the sweep ends, each after a comma
            /// (`, 372 kept, 9 on the Pareto front`).
            pub fn said(&self) -> String {
                let mut said = String::new();
                $(
                    if let Some(s) = self.$first.as_ref().and_then(Reduction::said) {
                        said.push_str(", ");
                        said.push_str(&s);
                    }
                )*
                said
            }
        }
    };
}
