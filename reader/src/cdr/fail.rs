//! The internal error of the decoders: what went wrong where, with the
//! field path collected on its way up, finished into a [`CdrError`].

use super::CdrError;

/// One step of a field path, recorded while an error travels up.
#[derive(Debug)]
pub(super) enum Seg {
    Field(String),
    Index(usize),
}

#[derive(Debug)]
pub(super) enum FailKind {
    Short {
        needed: usize,
        offset: usize,
    },
    TooLong {
        declared: u32,
        offset: usize,
        needed: u64,
        remaining: usize,
    },
    Bound {
        declared: usize,
        bound: usize,
        offset: usize,
    },
    Empties {
        count: usize,
        offset: usize,
    },
}

/// An error inside the message; the path is collected innermost first.
#[derive(Debug)]
pub(super) struct Fail {
    kind: FailKind,
    path: Vec<Seg>,
}

pub(super) type Res<T> = std::result::Result<T, Box<Fail>>;

pub(super) fn fail(kind: FailKind) -> Box<Fail> {
    Box::new(Fail {
        kind,
        path: Vec::new(),
    })
}

impl Fail {
    pub(super) fn in_field(mut self: Box<Self>, name: &str) -> Box<Self> {
        self.path.push(Seg::Field(name.to_owned()));
        self
    }

    pub(super) fn in_index(mut self: Box<Self>, i: usize) -> Box<Self> {
        self.path.push(Seg::Index(i));
        self
    }

    pub(super) fn finish(self, type_name: &str, len: usize) -> CdrError {
        let mut path = String::new();
        for seg in self.path.iter().rev() {
            match seg {
                Seg::Field(name) => {
                    if !path.is_empty() {
                        path.push('.');
                    }
                    path.push_str(name);
                }
                Seg::Index(i) => path.push_str(&format!("[{i}]")),
            }
        }
        let type_name = type_name.to_owned();
        match self.kind {
            FailKind::Short { needed, offset } => CdrError::TooShort {
                type_name,
                path,
                needed,
                offset,
                len,
            },
            FailKind::TooLong {
                declared,
                offset,
                needed,
                remaining,
            } => CdrError::LengthTooLarge {
                type_name,
                path,
                declared,
                offset,
                needed,
                remaining,
            },
            FailKind::Bound {
                declared,
                bound,
                offset,
            } => CdrError::BoundExceeded {
                type_name,
                path,
                declared,
                bound,
                offset,
            },
            FailKind::Empties { count, offset } => CdrError::TooManyEmpty {
                type_name,
                path,
                count,
                offset,
                len,
            },
        }
    }
}
