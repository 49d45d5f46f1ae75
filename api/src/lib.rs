//! armplan api
