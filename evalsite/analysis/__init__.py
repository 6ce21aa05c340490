"""Analysis of studies: the paper's tables and figures with their statistics, and exports."""
