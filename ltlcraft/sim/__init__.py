"""The built-in co-simulation backend: two unicycles carrying a compliant object."""
