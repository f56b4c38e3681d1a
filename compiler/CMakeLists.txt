# The VCL compiler library and the vclc tool (filled in by the foundation issue).
