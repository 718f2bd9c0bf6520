"""cardem.modelgen: cell models written in cardem's model format (docs/model-format.md), checked for
their units and structure, and (in time) generated into ionic modules and imported from CellML."""
