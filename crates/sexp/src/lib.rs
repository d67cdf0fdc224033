//! SimSpark S-expressions.
