"""The ``encoding:`` section: one schema model per registered encoding (``genomes.ENCODINGS``).

Each model is ``{name: Literal[name], params: cls.Params}``, so the experiment
schema (and an editor) knows every encoding's parameters, and a bad parameter
is reported with its YAML line like any other key.  ``encoding:`` without
``name`` means the direct encoding.

Example::

    encoding: {name: direct, params: {n_in: 8, n_hidden: 6}}
"""
from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, create_model

from genomes import ENCODINGS

__all__ = ["DEFAULT_ENCODING", "ENCODING_MODELS", "EncodingConfig", "default_encoding",
           "encoding_params_dict"]

#: The encoding that ``encoding:`` without ``name`` (and the embedded default) means.
DEFAULT_ENCODING = "direct"


def _encoding_model(name: str, cls: type) -> type:
    params_model = getattr(cls, "Params", None)
    if not (isinstance(params_model, type) and issubclass(params_model, BaseModel)):
        raise TypeError(f"genomes.ENCODINGS[{name!r}] ({cls.__name__}) has no pydantic "
                        "'Params' model: every registered encoding needs one")
    camel = "".join(part.capitalize() for part in name.split("_"))
    return create_model(
        f"{camel}EncodingConfig", __config__=ConfigDict(extra="forbid", frozen=True),
        __doc__=f"The {name!r} encoding (genomes.ENCODINGS) and its parameters.",
        name=(Literal[name], ...),
        params=(params_model, Field(default_factory=params_model)))


#: name -> schema model of that encoding, in name order.
ENCODING_MODELS: dict[str, type] = {
    name: _encoding_model(name, cls) for name, cls in sorted(ENCODINGS.items())}
if DEFAULT_ENCODING not in ENCODING_MODELS:
    raise TypeError(f"genomes.ENCODINGS lacks the default encoding {DEFAULT_ENCODING!r}")


def _default_name(v):
    """``encoding:`` without ``name`` means the direct encoding."""
    if isinstance(v, dict) and "name" not in v:
        return {"name": DEFAULT_ENCODING, **v}
    return v


EncodingConfig = Annotated[Union[tuple(ENCODING_MODELS.values())],  # type: ignore[valid-type]
                           Field(discriminator="name"), BeforeValidator(_default_name)]


def default_encoding():
    """The embedded default ``encoding:`` (the direct encoding with its default parameters)."""
    return ENCODING_MODELS[DEFAULT_ENCODING].model_validate({"name": DEFAULT_ENCODING})


def encoding_params_dict(cfg) -> dict:
    """The encoding parameters of an ``ExperimentConfig`` as a plain dict."""
    return cfg.encoding.params.model_dump(mode="json")
