//! Hand-written ndarray neural networks (being written).
