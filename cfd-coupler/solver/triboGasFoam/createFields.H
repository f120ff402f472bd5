// * * * * * * * * * * * * * Physical properties  * * * * * * * * * * * * * //

Info<< "Reading transportProperties\n" << endl;

IOdictionary transportProperties
(
    IOobject
    (
        "transportProperties",
        runTime.constant(),
        mesh,
        IOobject::MUST_READ_IF_MODIFIED,
        IOobject::NO_WRITE
    )
);

// Kinematic viscosity of the gas [m^2/s]
dimensionedScalar nu("nu", dimViscosity, transportProperties);

// Gas density [kg/m^3]; converts the particle source [N/m^3] to the
// kinematic form of the momentum equation
dimensionedScalar rho("rho", dimDensity, transportProperties);


#include "createCouplingFields.H"


// * * * * * * * * * * * * * * * Gas fields * * * * * * * * * * * * * * * * //

Info<< "Reading field p\n" << endl;
volScalarField p
(
    IOobject
    (
        "p",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

Info<< "Reading field U\n" << endl;
volVectorField U
(
    IOobject
    (
        "U",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);


// Face values of the void fraction, refreshed in updateCouplingFields.H
surfaceScalarField voidfractionf
(
    "voidfractionf",
    fvc::interpolate(voidfraction)
);


// * * * * * * * * * * * * * * * * Flux * * * * * * * * * * * * * * * * * * //

// phi is the superficial volume flux eps_f*(U_f & S_f) [m^3/s]
Info<< "Reading/calculating face flux field phi\n" << endl;
surfaceScalarField phi
(
    IOobject
    (
        "phi",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    voidfractionf*fvc::flux(U)
);


label pRefCell = 0;
scalar pRefValue = 0.0;
setRefCell(p, mesh.solutionDict().subDict("PISO"), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());


// * * * * * * * * * * * * Mean-flux driving gradient * * * * * * * * * * * //

#include "meanFlux.H"
meanFluxDriver meanFlux(couplingProperties, mesh);


// * * * * * * * * * * * * * * * Socket coupler * * * * * * * * * * * * * * //

triboGasCoupler coupler;
const volScalarField* couplerRho = nullptr;     // p is kinematic
if (useCoupler)
{
    coupler.connect
    (
        couplingProperties, mesh, runTime, rho.value(), nu.value(), modelType
    );
}
