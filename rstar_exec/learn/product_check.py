"""The checks of a ``SELECTOR_SET`` command's model product, shared by ground and board.

``rstar validate`` (statically, :func:`rstar_exec.sequence.products.check_products`) and
the executive (at the command, :mod:`rstar_exec.executive.selection`) run the same
:func:`check_selector_product`, so a product the ground accepted is refused on board only
when the file changed in between. A problem is a ``(rule, message)`` pair: the caller
locates it (the command's line on the ground, a fault on board).

Rules:

- ``selector-product-name``: ``LEARNED`` or ``GUARDED`` without a product or pin,
  ``RSTAR`` with one, a name that is not a plain file name inside the products folder
  (no ``/``, ``..``, hidden file);
- ``selector-sha256``: a pin that is not 64 lowercase hex digits;
- ``selector-product-missing``: no such regular file in the folder;
- the model door's own rules (``model-file``, ``model-checksum``, ``model-schema``,
  ``model-pin`` for another dictionary or graph, ``model-modes``, ...): the file does not
  load (its first diagnostic, with its own place in the file);
- ``selector-product-pin``: the file's envelope sha256 is not the command's pin;
- ``selector-product-kind``: a learner, or a feature vector, the selector cannot fly.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rstar_exec.errors import InputError

SELECTORS = ("RSTAR", "LEARNED", "GUARDED")
"""The selector enum of ``SELECTOR_SET`` (the dictionary's values, in its order)."""

ACCEPTS: dict[str, tuple[str, ...]] = {
    "RSTAR": (),
    "LEARNED": ("seed000-pwc-fqi", "seed001-gp-fqi"),
    "GUARDED": ("seed000-pwc-fqi", "seed001-gp-fqi"),
}
"""Per selector, the model learners it flies (``RSTAR`` takes no product)."""

RULES: dict[str, str] = {
    "selector-product-name": "a SELECTOR_SET product name that is absent, extra or not a plain "
    "file name in the products folder",
    "selector-sha256": "a SELECTOR_SET sha256 pin that is not 64 lowercase hex digits",
    "selector-product-missing": "the SELECTOR_SET product is not a file of the products folder",
    "selector-product-pin": "the product's envelope sha256 is not the command's pin",
    "selector-product-kind": "a product of a kind (learner, features) the selector cannot fly",
}

_HEX64 = re.compile(r"^[0-9a-f]{64}$")


@dataclass(frozen=True, slots=True)
class ProductProblem:
    """One reason a ``SELECTOR_SET`` cannot take effect."""

    rule: str
    message: str
    arg: str  # the argument it is about (to locate it): product or model_sha256


def check_selector_product(
    folder: Path, selector: str, product: str, sha256: str, dictionary: Any, graph: Any
) -> tuple[Any, list[ProductProblem]]:
    """Load and check the product a ``SELECTOR_SET`` names (module docstring).

    Args:
        folder: the products folder.
        selector: ``RSTAR``, ``LEARNED`` or ``GUARDED``.
        product: the file name inside ``folder`` ('' for none).
        sha256: the pin of the file's envelope sha256 ('' for none).
        dictionary: the dictionary in use (the model must be trained against it).
        graph: the feasibility graph in use (likewise).

    Returns:
        ``(model, problems)``: the loaded :class:`~rstar_exec.learn.product.ModelProduct`
        (None for ``RSTAR`` or on any problem) and every problem found.
    """
    if selector == "RSTAR":
        extra = [
            ProductProblem("selector-product-name", f"RSTAR takes no {arg} (got {value!r})", arg)
            for arg, value in (("product", product), ("model_sha256", sha256))
            if value
        ]
        return None, extra
    problems: list[ProductProblem] = []
    if not product:
        problems.append(
            ProductProblem(
                "selector-product-name", f"{selector} needs a product file name", "product"
            )
        )
    elif "/" in product or "\\" in product or product.startswith(".") or "\0" in product:
        problems.append(
            ProductProblem(
                "selector-product-name",
                f"product {product!r} is not a plain file name inside the products folder",
                "product",
            )
        )
    if not _HEX64.match(sha256):
        problems.append(
            ProductProblem(
                "selector-sha256",
                f"sha256 {sha256[:70]!r} is not 64 lowercase hex digits (the model file's "
                "envelope 'sha256')",
                "model_sha256",
            )
        )
    if problems:
        return None, problems
    path = folder / product
    if not path.is_file():
        return None, [
            ProductProblem(
                "selector-product-missing",
                f"product {product!r} is not a file of the products folder {folder}",
                "product",
            )
        ]
    from rstar_exec.learn.features import FEATURE_NAMES
    from rstar_exec.learn.product import load_model

    try:
        model = load_model(path, dictionary, graph)
    except InputError as exc:
        first = exc.diagnostics[0]
        return None, [ProductProblem(first.rule, f"product refused: {first.format()}", "product")]
    if model.sha256 != sha256:
        return None, [
            ProductProblem(
                "selector-product-pin",
                f"product {product!r} has sha256 {model.sha256[:12]}…, the command pins "
                f"{sha256[:12]}… (another file, or it changed after the sequence was written)",
                "model_sha256",
            )
        ]
    if model.payload.learner not in ACCEPTS[selector]:
        return None, [
            ProductProblem(
                "selector-product-kind",
                f"{selector} flies {list(ACCEPTS[selector])}, not a {model.payload.learner} model",
                "product",
            )
        ]
    if tuple(model.payload.features) != FEATURE_NAMES:
        return None, [
            ProductProblem(
                "selector-product-kind",
                f"the model's {len(model.payload.features)} input features are not the "
                f"{len(FEATURE_NAMES)} the executive computes on board (features version)",
                "product",
            )
        ]
    return model, []
