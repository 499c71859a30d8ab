//! Typed table contracts: one definition of a table's columns that its
//! producer writes with and its consumers read by.
//!
//! [`table_contract!`](crate::table_contract) declares a table as a Rust
//! struct, one field per column. It generates, in a module of the table's
//! name:
//!
//! * `Row`, one row as a struct;
//! * `Rows`, a column buffer: `push(Row)`, `len()`, `take_batch()`, also
//!   through the [`RowBuffer`] trait, so that a writer can drain any
//!   table's buffer without knowing its columns;
//! * `col::FIELD`, each column's name as a `&'static str` constant, so a
//!   consumer that names a column by its constant stops compiling when the
//!   column is renamed;
//! * `SPEC`, the [`TableSpec`] (names, types, meanings) from which the
//!   Arrow schema is built and against which the docs are tested.
//!
//! Items written after the column block (a table's typed result object,
//! say) are placed in the same module, so that everything a consumer needs
//! about one table has one path.
//!
//! ```
//! chain_io::table_contract! {
//!     /// A tiny table.
//!     pub mod speeds = "speeds" {
//!         /// sample time, µs
//!         t_us: f64,
//!         /// 1-based grain
//!         grain: u32,
//!     }
//! }
//! let mut rows = speeds::Rows::default();
//! rows.push(speeds::Row { t_us: 0.5, grain: 3 });
//! assert_eq!(speeds::col::grain, "grain");
//! assert_eq!(speeds::SPEC.columns[0].ty, chain_io::ColumnType::F64);
//! let batch = rows.take_batch().unwrap();
//! assert_eq!(batch.num_rows(), 1);
//! assert_eq!(batch.schema().field(1).name(), "grain");
//! assert!(rows.take_batch().is_none());
//!
//! // Any table's buffer, drained by a writer that knows only the trait:
//! use chain_io::RowBuffer;
//! rows.push(speeds::Row { t_us: 1.0, grain: 1 });
//! let buffer: &mut dyn RowBuffer = &mut rows;
//! assert_eq!((buffer.spec().name, buffer.len()), ("speeds", 1));
//! ```

use std::sync::Arc;

use arrow_array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use arrow_schema::{DataType, Field, Schema, SchemaRef};

/// The column types the toolkit's tables use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    /// `f64`, Arrow's Float64.
    F64,
    /// `u32`, Arrow's UInt32.
    U32,
    /// `u64`, Arrow's UInt64.
    U64,
    /// `bool`, Arrow's Boolean.
    Bool,
}

impl ColumnType {
    /// The Arrow type of a column of this type.
    pub fn data_type(self) -> DataType {
        match self {
            ColumnType::F64 => DataType::Float64,
            ColumnType::U32 => DataType::UInt32,
            ColumnType::U64 => DataType::UInt64,
            ColumnType::Bool => DataType::Boolean,
        }
    }

    /// The spelling in the docs' column tables (`f64`, `u32`, …).
    pub fn doc_name(self) -> &'static str {
        match self {
            ColumnType::F64 => "f64",
            ColumnType::U32 => "u32",
            ColumnType::U64 => "u64",
            ColumnType::Bool => "bool",
        }
    }
}

/// One column of a contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnSpec {
    /// The column's name.
    pub name: &'static str,
    /// Its type.
    pub ty: ColumnType,
    /// What the column holds (its doc comment).
    pub meaning: &'static str,
}

/// A table's columns, in order. Every column is non-null.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TableSpec {
    /// The table's name (the analysis or stage that writes it).
    pub name: &'static str,
    /// Its columns, in order.
    pub columns: &'static [ColumnSpec],
}

impl TableSpec {
    /// The Arrow schema: the columns in order, non-nullable.
    pub fn schema(&self) -> SchemaRef {
        Arc::new(Schema::new(
            self.columns
                .iter()
                .map(|c| Field::new(c.name, c.ty.data_type(), false))
                .collect::<Vec<_>>(),
        ))
    }

    /// The column names in order.
    pub fn names(&self) -> Vec<&'static str> {
        self.columns.iter().map(|c| c.name).collect()
    }

    /// The column named `name`, if the table has one.
    pub fn column(&self, name: &str) -> Option<&ColumnSpec> {
        self.columns.iter().find(|c| c.name == name)
    }
}

/// A Rust type that can be a column (maps to a [`ColumnType`]).
pub trait ColumnValue: Copy {
    /// Its column type.
    const TYPE: ColumnType;
    /// A column of `values`, as an Arrow array.
    fn into_array(values: Vec<Self>) -> ArrayRef;
}

impl ColumnValue for f64 {
    const TYPE: ColumnType = ColumnType::F64;
    fn into_array(values: Vec<Self>) -> ArrayRef {
        Arc::new(Float64Array::from(values))
    }
}

impl ColumnValue for u32 {
    const TYPE: ColumnType = ColumnType::U32;
    fn into_array(values: Vec<Self>) -> ArrayRef {
        Arc::new(UInt32Array::from(values))
    }
}

impl ColumnValue for u64 {
    const TYPE: ColumnType = ColumnType::U64;
    fn into_array(values: Vec<Self>) -> ArrayRef {
        Arc::new(UInt64Array::from(values))
    }
}

impl ColumnValue for bool {
    const TYPE: ColumnType = ColumnType::Bool;
    fn into_array(values: Vec<Self>) -> ArrayRef {
        Arc::new(BooleanArray::from(values))
    }
}

/// Rows of one table buffered column by column until a writer drains them:
/// the `Rows` that [`table_contract!`](crate::table_contract) generates.
pub trait RowBuffer {
    /// The table these rows belong to.
    fn spec(&self) -> &'static TableSpec;
    /// Rows buffered.
    fn len(&self) -> usize;
    /// Whether no rows are buffered.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The buffered rows as one record batch of [`Self::spec`]'s schema
    /// (emptying the buffer), or `None` when there are none.
    fn take_batch(&mut self) -> Option<RecordBatch>;
}

/// Declares a table contract: a module of the table's name holding `Row`,
/// `Rows` (a [`RowBuffer`](crate::RowBuffer)), the `col::FIELD` name
/// constants and `SPEC`, its [`TableSpec`](crate::TableSpec); items after
/// the column block go into the same module. [`tables`](crate::tables)
/// declares every analysis table with it.
#[macro_export]
macro_rules! table_contract {
    (
        $(#[$meta:meta])*
        $vis:vis mod $module:ident = $table:literal {
            $( $(#[doc = $doc:literal])+ $field:ident : $ty:ty ),+ $(,)?
        }
        $( $extra:item )*
    ) => {
        $(#[$meta])*
        $vis mod $module {
            /// One row of the table.
            #[derive(Debug, Clone, Copy, PartialEq)]
            pub struct Row {
                $( $(#[doc = $doc])+ pub $field: $ty, )+
            }

            /// The column names, as constants.
            #[allow(non_upper_case_globals)]
            pub mod col {
                $(
                    #[doc = concat!("`", stringify!($field), "`")]
                    pub const $field: &str = stringify!($field);
                )+
            }

            /// The contract: names, types and meanings, in column order.
            pub const SPEC: $crate::TableSpec = $crate::TableSpec {
                name: $table,
                columns: &[
                    $( $crate::ColumnSpec {
                        name: stringify!($field),
                        ty: <$ty as $crate::ColumnValue>::TYPE,
                        meaning: concat!($($doc),+),
                    }, )+
                ],
            };

            /// Rows buffered column by column until they are written.
            #[derive(Debug, Clone, Default)]
            pub struct Rows {
                $( $field: Vec<$ty>, )+
            }

            impl Rows {
                /// Buffers one row.
                #[inline]
                pub fn push(&mut self, row: Row) {
                    $( self.$field.push(row.$field); )+
                }

                /// Rows buffered.
                pub fn len(&self) -> usize {
                    $crate::table_contract!(@first $(self.$field.len()),+)
                }

                /// Whether no rows are buffered.
                pub fn is_empty(&self) -> bool {
                    self.len() == 0
                }

                /// The buffered rows as one record batch (emptying the
                /// buffer), or `None` when there are none.
                pub fn take_batch(&mut self) -> Option<$crate::arrow_array::RecordBatch> {
                    if self.is_empty() {
                        return None;
                    }
                    let columns: Vec<$crate::arrow_array::ArrayRef> = vec![
                        $( <$ty as $crate::ColumnValue>::into_array(std::mem::take(&mut self.$field)), )+
                    ];
                    Some(
                        $crate::arrow_array::RecordBatch::try_new(SPEC.schema(), columns)
                            .expect("the buffers match the contract by construction"),
                    )
                }
            }

            impl $crate::RowBuffer for Rows {
                fn spec(&self) -> &'static $crate::TableSpec {
                    &SPEC
                }
                fn len(&self) -> usize {
                    Rows::len(self)
                }
                fn take_batch(&mut self) -> Option<$crate::arrow_array::RecordBatch> {
                    Rows::take_batch(self)
                }
            }

            $( $extra )*
        }
    };
    (@first $a:expr $(, $rest:expr)*) => { $a };
}
