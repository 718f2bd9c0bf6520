cardem_add_module(gap_junction SOURCES gap_junction.c)
