"""The package version (one place; the dataset format has its own, :data:`pushdata.format.schema.SCHEMA_VERSION`)."""

__version__ = "0.1.0"
