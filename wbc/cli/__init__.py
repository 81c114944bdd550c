"""The command line (``wbc``): its parser, subcommands and the benchmark against a peer."""
