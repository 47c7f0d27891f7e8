//! Classic rasterisation and antialiasing algorithms, written to be traced by hand.
