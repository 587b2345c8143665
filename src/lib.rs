//! pumalab
