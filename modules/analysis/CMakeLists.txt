cardem_add_module(activation SOURCES activation.c)
