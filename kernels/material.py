"""The polyethylene's linear elasticity, in the forms the contact models need (docs/model.md §6).

One place for the material law: the elastic foundation's stiffness and the finite-element
model's Lame constants both come from E [MPa] and nu [-] here.
"""


def constrained_modulus_mpa(elastic_modulus_mpa: float, poisson_ratio: float) -> float:
    """(1 - nu) E / ((1 + nu)(1 - 2 nu)) [MPa]: the stiffness of a laterally confined layer."""
    nu = poisson_ratio
    return (1.0 - nu) * elastic_modulus_mpa / ((1.0 + nu) * (1.0 - 2.0 * nu))


def foundation_stiffness_mpa_per_mm(
    elastic_modulus_mpa: float, poisson_ratio: float, thickness_mm: float
) -> float:
    """Elastic-foundation stiffness K = (1 - nu) E / ((1 + nu)(1 - 2 nu) d) [MPa/mm]."""
    return constrained_modulus_mpa(elastic_modulus_mpa, poisson_ratio) / thickness_mm


def lame_constants(elastic_modulus_mpa: float, poisson_ratio: float) -> tuple[float, float]:
    """(lambda, mu) [MPa] from E [MPa] and nu [-]."""
    e, nu = elastic_modulus_mpa, poisson_ratio
    return e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu))
