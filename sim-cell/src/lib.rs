//! A simulated kitting workcell speaking CRCL over TCP, with vision and fault injection.
