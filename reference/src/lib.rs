//! Software reference rasteriser following lavapipe's rules.
