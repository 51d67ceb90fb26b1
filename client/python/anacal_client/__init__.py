"""anacal_client: Python client of anacald (gRPC API anacal.v1).

    from anacal_client import Client
    with Client("127.0.0.1:50051") as c:
        table = c.measure("image.fits")

Generated stubs live under anacal_client._proto (wire package anacal.v1); most users never
need them.
"""
from .client import FINAL_JOB_STATES, Client, SimulationResult, is_multi_address, service_config
from .errors import AnacalError
from ._table import CatalogAssembler, catalog_table, header_meta

__version__ = "0.1.0"
__all__ = ["Client", "AnacalError", "SimulationResult", "catalog_table", "CatalogAssembler",
           "header_meta", "service_config", "is_multi_address", "FINAL_JOB_STATES", "__version__"]
