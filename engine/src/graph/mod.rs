//! The render graph: declared passes, derived barriers and layouts, culling, aliasing.
