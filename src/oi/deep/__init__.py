"""Deep Option-Interruption (Li et al. 2018, Sec. IV-B): the paper's CNN trained with A3C or A2C.

The layout follows the paper:

* :mod:`oi.deep.network`: the convolutional network of Sec. IV-B and its two sets of heads.
* :mod:`oi.deep.returns` and :mod:`oi.deep.losses`: the update rules of Sec. III-B as pure
  functions (Eq. 6, Eq. 7, Algorithm 1), one per equation.
* :mod:`oi.deep.options`: call-and-return execution of the move options, batched over environments.
* :mod:`oi.deep.agent`: acting (sample an option or an action, keep what the update needs).
* :mod:`oi.deep.sync` and :mod:`oi.deep.async_`: the synchronous A2C and asynchronous A3C runners.
* :mod:`oi.deep.checkpoint`, :mod:`oi.deep.logging`, :mod:`oi.deep.run`: run folders.
* :mod:`oi.deep.evaluate` and :mod:`oi.deep.fig6`: greedy evaluation and the Fig. 6 experiment.

Torch is imported by these modules, never by :mod:`oi` itself.
"""
