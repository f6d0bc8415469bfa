"""The paper's guarantees as pure functions of a trace: verdict, signed
robustness margin (negative = violated) and witness."""

__all__: list[str] = []
