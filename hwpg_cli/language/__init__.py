"""The command language of jrl-walkgen (``:name arg arg …``): tokens, registry, parser."""
