import { render } from 'preact';
import { LocationProvider, Route, Router } from 'preact-iso';
import { Layout } from './components/Layout';
import { CalibrationPage, CalibrationsPage } from './pages/Calibrations';
import { ComparePage } from './pages/Compare';
import { DesignPage, DesignsPage } from './pages/Designs';
import { Home } from './pages/Home';
import { RegionPage, RegionsPage } from './pages/Regions';
import { SearchPage, SearchesPage } from './pages/Searches';
import { SpecsPage } from './pages/Specs';
import { VerificationPage, VerificationsPage } from './pages/Verifications';
import { useUnits } from './units';
import './style.css';

function NotFound() {
  return (
    <section class="card">
      <h2>Page not found</h2>
      <p>
        Nothing here. Go to the <a href="/">overview</a>.
      </p>
    </section>
  );
}

export function App() {
  // Every page shows lengths and angles in the chosen units: a change renders them all anew.
  useUnits();
  return (
    <LocationProvider scope={/^\/(?!api(\/|$))/}>
      <Layout>
        <Router>
          <Route path="/" component={Home} />
          <Route path="/specs" component={SpecsPage} />
          <Route path="/regions" component={RegionsPage} />
          <Route path="/regions/:id" component={RegionPage} />
          <Route path="/searches" component={SearchesPage} />
          <Route path="/searches/:id" component={SearchPage} />
          <Route path="/verifications" component={VerificationsPage} />
          <Route path="/verifications/:id" component={VerificationPage} />
          <Route path="/calibrations" component={CalibrationsPage} />
          <Route path="/calibrations/:id" component={CalibrationPage} />
          <Route path="/designs" component={DesignsPage} />
          <Route path="/designs/:id" component={DesignPage} />
          <Route path="/compare" component={ComparePage} />
          <Route default component={NotFound} />
        </Router>
      </Layout>
    </LocationProvider>
  );
}

render(<App />, document.getElementById('app')!);
