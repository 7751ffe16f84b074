//! candump -L log reading and writing (being written on main by the lead).
