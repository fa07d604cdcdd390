"""External loads and the time signals that scale them."""
