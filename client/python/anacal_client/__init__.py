"""anacal_client: Python client of anacald (gRPC API anacal.v1).

    from anacal_client import Client
    with Client("127.0.0.1:50051") as c:
        table = c.measure("image.fits")

    import anacal_client as ac                      # the light steps, in this process
    prof = ac.profile(["cat.fits"], center=(2499.5, 2499.5))
    fit = ac.fit_profile(prof, z_lens=0.25, z_source=1.0)

Generated stubs live under anacal_client._proto (wire package anacal.v1); most users never
need them.
"""
from .client import FINAL_JOB_STATES, Client, SimulationResult, is_multi_address, service_config
from .errors import AnacalError
from .analysis import (AnacalCommandError, CovarianceResult, FitResult, Parameter, ShearResult, covariance,
                       fit_catalog, fit_profile, profile, shear)
from ._table import CatalogAssembler, catalog_table, header_meta

__version__ = "0.1.0"
__all__ = ["Client", "AnacalError", "SimulationResult", "catalog_table", "CatalogAssembler",
           "header_meta", "service_config", "is_multi_address", "FINAL_JOB_STATES", "__version__",
           "shear", "profile", "fit_profile", "fit_catalog", "covariance", "FitResult", "ShearResult",
           "CovarianceResult", "Parameter", "AnacalCommandError"]
