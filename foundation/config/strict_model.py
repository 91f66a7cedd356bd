"""Base of every configuration section: unknown keys are errors, values are immutable."""

import pydantic


class StrictModel(pydantic.BaseModel):
    model_config = pydantic.ConfigDict(extra="forbid", frozen=True)
