cardem_add_module(cell_strain SOURCES cell_strain.c)
cardem_add_module(static_grid SOURCES static_grid.c)
