// particleForceFlux.H - the face flux of the explicit particle force, the same
// in both gas solvers' pressure correctors (pEqn.H):
//     phiForces = coeff_f (Fsrc_f & S)
// with coeff_f = rAU_f (triboGasFoam) or (rho rAU)_f (triboRhoGasFoam).  On
// fixed-velocity patches the boundary flux must stay eps_b [rho_b] (U_b & S):
// there it is zero, unless p is fixedFluxPressure, where it carries the whole
// particle source (Fsrc - Kimp U_b), so that constrainPressure sets the
// pressure gradient that balances the particle force at the patch.

#ifndef particleForceFlux_H
#define particleForceFlux_H

#include "fixedFluxPressureFvPatchScalarField.H"

namespace Foam
{
    inline tmp<surfaceScalarField> particleForceFlux
    (
        const surfaceScalarField& coeff,
        const volVectorField& Fsrc,
        const volScalarField& Kimp,
        const volVectorField& U,
        const volScalarField& p
    )
    {
        tmp<surfaceScalarField> tphi(new surfaceScalarField("phiForces", coeff*fvc::flux(Fsrc)));
        surfaceScalarField::Boundary& phiBf = tphi.ref().boundaryFieldRef();
        const fvMesh& mesh = U.mesh();

        forAll(phiBf, patchi)
        {
            const fvPatchVectorField& Up = U.boundaryField()[patchi];

            if (!Up.assignable())
            {
                if (isA<fixedFluxPressureFvPatchScalarField>(p.boundaryField()[patchi]))
                {
                    phiBf[patchi] =
                        coeff.boundaryField()[patchi]
                       *(
                            mesh.Sf().boundaryField()[patchi]
                          & (
                                Fsrc.boundaryField()[patchi]
                              - Kimp.boundaryField()[patchi]*Up
                            )
                        );
                }
                else
                {
                    phiBf[patchi] = Zero;
                }
            }
        }
        return tphi;
    }
}

#endif
