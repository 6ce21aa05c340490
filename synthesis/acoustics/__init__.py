"""Speech as parameters: WORLD analysis and synthesis at the HMMs' frame rate (paper section 5),
and the measures that compare one speech signal with another."""
